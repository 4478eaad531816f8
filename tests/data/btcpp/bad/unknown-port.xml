<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <wander sped="0.3"/>
  </BehaviorTree>
</root>

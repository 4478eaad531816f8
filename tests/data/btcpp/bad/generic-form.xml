<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Control ID="Sequence">
      <Action ID="wander" speed="0.3"/>
      <Action ID="wnder"/>
    </Control>
  </BehaviorTree>
</root>

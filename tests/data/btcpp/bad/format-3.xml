<root BTCPP_format="3">
  <BehaviorTree ID="Main">
    <catch_item/>
  </BehaviorTree>
</root>

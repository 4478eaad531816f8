<root BTCPP_format="4">
  <BehaviorTree ID="sequence"><catch_item/></BehaviorTree>
</root>

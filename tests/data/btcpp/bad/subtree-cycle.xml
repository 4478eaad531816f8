<root BTCPP_format="4" main_tree_to_execute="A">
  <BehaviorTree ID="A">
    <Sequence><catch_item/><SubTree ID="B"/></Sequence>
  </BehaviorTree>
  <BehaviorTree ID="B">
    <Fallback><SubTree ID="A"/><wander/></Fallback>
  </BehaviorTree>
</root>

<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Fallback>
      <SubTree ID="GetItm"/>
      <catch_item/>
    </Fallback>
  </BehaviorTree>
  <BehaviorTree ID="GetItem">
    <catch_item/>
  </BehaviorTree>
</root>

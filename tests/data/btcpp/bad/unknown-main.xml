<root BTCPP_format="4" main_tree_to_execute="Mian">
  <BehaviorTree ID="Main"><catch_item/></BehaviorTree>
</root>

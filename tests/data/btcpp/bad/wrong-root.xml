<tree BTCPP_format="4"><BehaviorTree ID="Main"><catch_item/></BehaviorTree></tree>

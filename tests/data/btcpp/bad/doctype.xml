<?xml version="1.0"?>
<!DOCTYPE root [<!ENTITY a "aaaaaaaaaa">]>
<root BTCPP_format="4"><BehaviorTree ID="Main"><catch_item/></BehaviorTree></root>

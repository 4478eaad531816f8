<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Inverter><catch_item/><wander/></Inverter>
      <Fallback/>
      <MFCondition/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Two"><catch_item/><wander/></BehaviorTree>
</root>

<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <MFCondition expression="$leading"/>
      <SubTree ID="Go" speed="0.4"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Go">
    <move_to_home speed="{sped}"/>
  </BehaviorTree>
</root>

<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence>
      <SubTree ID="Go" speed="0.4"/>
      <SubTree ID="Go"/>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Go">
    <move_to_home speed="{speed}"/>
  </BehaviorTree>
</root>

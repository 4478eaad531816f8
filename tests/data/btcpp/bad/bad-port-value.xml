<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <ReactiveSequence>
      <wander speed="fast"/>
      <MFRetry attempts="0"><catch_item/></MFRetry>
      <MFParallel policy="success_on_som"><catch_item/></MFParallel>
    </ReactiveSequence>
  </BehaviorTree>
</root>

<root BTCPP_format="4">
  <BehaviorTree ID="robot">
    <ReactiveFallback>
      <ReactiveSequence>
        <MFDecisionIs key="GET-ITEM"/>
        <wander/>
      </ReactiveSequence>
      <MFIdle/>
    </ReactiveFallback>
  </BehaviorTree>
</root>

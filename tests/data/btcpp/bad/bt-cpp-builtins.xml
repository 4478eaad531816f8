<root BTCPP_format="4">
  <BehaviorTree ID="Main">
    <Sequence>
      <Parallel success_count="1" failure_count="1"><catch_item/><wander/></Parallel>
      <RetryUntilSuccessful num_attempts="3"><catch_item/></RetryUntilSuccessful>
      <Timeout msec="500"><wander/></Timeout>
    </Sequence>
  </BehaviorTree>
</root>

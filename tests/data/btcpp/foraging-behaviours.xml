<root BTCPP_format="4" main_tree_to_execute="BRING-ITEM-TO-HOME@leader">
  <BehaviorTree ID="BRING-ITEM-TO-HOME@leader">
    <MFTimeout name="impatience 180s" seconds="180.0">
      <ReactiveFallback name="BRING-ITEM-TO-HOME as leader">
        <MFCondition name="complete?" expression="me.holding == none"/>
        <MFParallel name="BRING-ITEM-TO-HOME/leader" policy="success_on_one" synchronise="false">
          <cb_protocol name="mate present?" protocol="recruit" cb="BRING-ITEM-TO-HOME" role="caller" params='{"answer_window": 1.0, "call_timeout": 10.0, "confirm_timeout": 5.0, "mate_lost": 5.0, "heartbeat": 1.25}'/>
          <Sequence name="sequence">
            <Fallback name="find a mate or give up">
              <MFTimeout name="timeout" seconds="60.0">
                <SubTree ID="NEGOTIATE" leading="true"/>
              </MFTimeout>
              <ForceFailure name="success_is_failure">
                <give_up name="GiveUp" protocol="recruit" role="caller"/>
              </ForceFailure>
            </Fallback>
            <ReactiveFallback name="find home">
              <SubTree ID="STAY-WITH-MATE"/>
              <move_to_home name="GoToHome" speed="0.3" tolerance="1.0"/>
              <wander name="Wander" speed="0.3" turn_every="6.0"/>
            </ReactiveFallback>
            <ForceSuccess name="failure_is_success">
              <MFRetry name="retry" attempts="20">
                <ReactiveFallback name="selector">
                  <MFCondition name="not any robot where id != me.partner an…" expression="not any robot where id != me.partner and (any home where dist(x, y, outer.x, outer.y) &lt; 1.0)"/>
                  <Inverter name="inverter">
                    <wait name="WaitForHomeFree" seconds="0.5"/>
                  </Inverter>
                </ReactiveFallback>
              </MFRetry>
            </ForceSuccess>
            <ReactiveFallback name="enter home">
              <SubTree ID="STAY-WITH-MATE"/>
              <enter_home name="EnterHomeArea" protocol="recruit" role="caller" speed="0.3" tolerance="0.4" depth="0.1"/>
            </ReactiveFallback>
          </Sequence>
        </MFParallel>
      </ReactiveFallback>
    </MFTimeout>
  </BehaviorTree>
  <BehaviorTree ID="BRING-ITEM-TO-HOME@supporter">
    <MFTimeout name="impatience 180s" seconds="180.0">
      <ReactiveFallback name="BRING-ITEM-TO-HOME as supporter">
        <MFParallel name="BRING-ITEM-TO-HOME/supporter" policy="success_on_one" synchronise="false">
          <cb_protocol name="mate present?" protocol="recruit" cb="BRING-ITEM-TO-HOME" role="volunteer" params='{"answer_window": 1.0, "call_timeout": 10.0, "confirm_timeout": 5.0, "mate_lost": 5.0, "heartbeat": 1.25}'/>
          <Sequence name="sequence">
            <SubTree ID="NEGOTIATE" leading="false"/>
            <follow_peer name="Support" protocol="recruit" role="volunteer" engaged="committed" distance="0.4" speed="0.45"/>
          </Sequence>
        </MFParallel>
      </ReactiveFallback>
    </MFTimeout>
  </BehaviorTree>
  <BehaviorTree ID="GET-ITEM">
    <ReactiveFallback name="GET-ITEM">
      <ReactiveSequence name="catch it">
        <MFCondition name="any item where distance &lt; 0.2 and held_…" expression="any item where distance &lt; 0.2 and held_by == none"/>
        <catch_item name="CatchItem"/>
      </ReactiveSequence>
      <ReactiveSequence name="go to it">
        <MFCondition name="any item where held_by == none" expression="any item where held_by == none"/>
        <move_to_nearest name="GoToItem" type="item" speed="0.4" tolerance="0.15"/>
      </ReactiveSequence>
      <wander name="Wander" speed="0.3" turn_every="6.0"/>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="NEGOTIATE">
    <ReactiveFallback name="NEGOTIATE">
      <Sequence name="as caller">
        <MFCondition name="$leading" expression="$leading"/>
        <protocol_input name="Call" protocol="recruit" role="caller" input="call" until="confirmed"/>
        <protocol_wait name="WaitForAMate" protocol="recruit" role="caller" state="confirmed" until="var.declared and any robot where id == me.partner and distance &lt;= 0.8"/>
      </Sequence>
      <Sequence name="as volunteer">
        <MFCondition name="not $leading" expression="not $leading"/>
        <protocol_answer name="AnswerYes" protocol="recruit" role="volunteer" agree="true"/>
        <approach_peer name="GoToMate" protocol="recruit" role="volunteer" waiting="waiting" engaged="committed" fallback="var.leader_at" distance="0.5"/>
      </Sequence>
    </ReactiveFallback>
  </BehaviorTree>
  <BehaviorTree ID="STAY-WITH-MATE">
    <ReactiveSequence name="STAY-WITH-MATE">
      <MFCondition name="not any robot where id == me.partner an…" expression="not any robot where id == me.partner and distance &lt; 0.9"/>
      <KeepRunningUntilFailure name="success_is_running">
        <protocol_wait name="WaitForAMate" protocol="recruit" role="caller" state="confirmed" until="var.declared and any robot where id == me.partner and distance &lt;= 0.8"/>
      </KeepRunningUntilFailure>
    </ReactiveSequence>
  </BehaviorTree>
  <TreeNodesModel>
    <SubTree ID="GET-ITEM"/>
    <SubTree ID="NEGOTIATE">
      <input_port name="leading" type="bool" default="true"/>
    </SubTree>
    <SubTree ID="STAY-WITH-MATE"/>
    <Condition ID="MFCondition">
      <input_port name="expression" type="std::string">a condition of mapfocus's language</input_port>
    </Condition>
    <Control ID="MFParallel">
      <input_port name="policy" type="std::string">success_on_all or success_on_one</input_port>
      <input_port name="synchronise" type="bool">skip the children that already succeeded</input_port>
    </Control>
    <Decorator ID="MFRetry">
      <input_port name="attempts" type="int">failures tolerated</input_port>
    </Decorator>
    <Decorator ID="MFTimeout">
      <input_port name="seconds" type="double">robot-clock seconds</input_port>
    </Decorator>
    <Action ID="approach_peer">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="waiting" type="std::string">the state in which I wait, standing still</input_port>
      <input_port name="engaged" type="std::string">the state in which I go to my partner</input_port>
      <input_port name="fallback" type="std::string">where to go when it is out of sight</input_port>
      <input_port name="distance" type="double" default="0.6">m</input_port>
      <input_port name="speed" type="double" default="0.4">m/s</input_port>
    </Action>
    <Action ID="catch_item"/>
    <Action ID="cb_protocol">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="cb" type="std::string" default="">the CB</input_port>
      <input_port name="params" type="json" default="{}">the protocol's parameters, by name</input_port>
    </Action>
    <Action ID="enter_home">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="input" type="std::string" default="finish">the input that ends my part</input_port>
      <input_port name="speed" type="double" default="0.3">m/s</input_port>
      <input_port name="tolerance" type="double" default="0.2">m from the centre</input_port>
      <input_port name="depth" type="double" default="inf">m inside the edge (inf: the centre only)</input_port>
    </Action>
    <Action ID="follow_peer">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="engaged" type="std::string">the state in which I follow</input_port>
      <input_port name="distance" type="double" default="0.5">m</input_port>
      <input_port name="speed" type="double" default="0.4">m/s</input_port>
    </Action>
    <Action ID="give_up">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="input" type="std::string" default="finish">the input that ends my part</input_port>
    </Action>
    <Action ID="move_to_home">
      <input_port name="speed" type="double" default="0.4">m/s</input_port>
      <input_port name="tolerance" type="double" default="0.3">arrival distance, m</input_port>
    </Action>
    <Action ID="move_to_nearest">
      <input_port name="type" type="std::string">object type</input_port>
      <input_port name="speed" type="double" default="0.4">m/s</input_port>
      <input_port name="tolerance" type="double" default="0.2">arrival distance, m</input_port>
    </Action>
    <Action ID="protocol_answer">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="agree" type="bool" default="true">false: always decline</input_port>
      <input_port name="accept" type="std::string" default="accept">the input that accepts an offer</input_port>
      <input_port name="decline" type="std::string" default="decline">the input that declines one</input_port>
    </Action>
    <Action ID="protocol_input">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="input" type="std::string">the input's name</input_port>
      <input_port name="until" type="std::string" default="">a state of the role to wait for ('': do not wait)</input_port>
      <input_port name="stop" type="bool" default="true">stand still while running</input_port>
    </Action>
    <Action ID="protocol_wait">
      <input_port name="protocol" type="std::string">a protocol declared under protocols:</input_port>
      <input_port name="role" type="std::string">one of its roles</input_port>
      <input_port name="state" type="std::string">the state to wait in</input_port>
      <input_port name="until" type="std::string">a condition: done waiting</input_port>
    </Action>
    <Action ID="wait">
      <input_port name="seconds" type="double">how long</input_port>
    </Action>
    <Action ID="wander">
      <input_port name="speed" type="double" default="0.3">m/s</input_port>
      <input_port name="turn_every" type="double" default="2.0">seconds between turns</input_port>
      <input_port name="stuck_after" type="double" default="1.0">seconds of too little progress before turning</input_port>
    </Action>
  </TreeNodesModel>
</root>

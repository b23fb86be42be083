<?xml version="1.0" encoding="UTF-8"?>
<!-- The FMI 3.0 twin of ball2: a hand-written Model Exchange FMU with a state event (the ball reaching the floor)
     and a time event (a kick at kick_time): der(h) = v, der(v) = a - g; at h = 0 falling v := -e v; at kick_time
     v := v + kick;
     standing still while the discrete input frozen is not 0. The kick is a time event, or with announced = 0 a
     step event (completedIntegratorStep asks for it). -->
<fmiModelDescription fmiVersion="3.0" modelName="ball3" instantiationToken="{3b7e9a41-5c2d-4f80-b6e1-9d0a8c7f6e53}"
                     description="bouncing ball, kicked once, Model Exchange only" generationTool="hand-written fixture"
                     variableNamingConvention="flat">
  <ModelExchange modelIdentifier="ball3" needsCompletedIntegratorStep="true" canGetAndSetFMUState="true"
                 canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="an FMI call failed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" tolerance="1e-8"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="h" valueReference="1" causality="output" variability="continuous" initial="exact" unit="m"
             start="1"/>
    <Float64 name="der(h)" valueReference="2" causality="local" variability="continuous" unit="m/s" derivative="1"/>
    <Float64 name="v" valueReference="3" causality="output" variability="continuous" initial="exact" unit="m/s"
             start="0"/>
    <Float64 name="der(v)" valueReference="4" causality="local" variability="continuous" unit="m/s2" derivative="3"/>
    <Float64 name="g" valueReference="5" causality="parameter" variability="fixed" unit="m/s2" start="9.81"/>
    <Float64 name="e" valueReference="6" causality="parameter" variability="tunable" start="0.7" min="0" max="1"/>
    <Float64 name="a" valueReference="7" causality="input" variability="continuous" unit="m/s2" start="0"/>
    <Float64 name="kick_time" valueReference="8" causality="parameter" variability="fixed" unit="s" start="0.8125"/>
    <Float64 name="kick" valueReference="9" causality="parameter" variability="fixed" unit="m/s" start="2"/>
    <Int32 name="bounces" valueReference="10" causality="output" variability="discrete" initial="exact" start="0"/>
    <Int32 name="frozen" valueReference="11" causality="input" variability="discrete" start="0"/>
    <Int32 name="announced" valueReference="12" causality="parameter" variability="fixed" start="1" min="0" max="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="1" dependenciesKind="constant"/>
    <Output valueReference="3" dependencies="3" dependenciesKind="constant"/>
    <Output valueReference="10" dependencies=""/>
    <ContinuousStateDerivative valueReference="2" dependencies="3 11" dependenciesKind="dependent dependent"/>
    <ContinuousStateDerivative valueReference="4" dependencies="7 11" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="2" dependencies="3 11"/>
    <InitialUnknown valueReference="4" dependencies="5 7 11"/>
    <EventIndicator valueReference="1"/>
  </ModelStructure>
</fmiModelDescription>

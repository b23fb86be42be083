<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written FMI 2.0 Model Exchange FMU with a state event (the ball reaching the floor) and a time event
     (a kick at kick_time): der(h) = v, der(v) = a - g; at h = 0 falling v := -e v; at kick_time v := v + kick;
     standing still while the discrete input frozen is not 0. The kick is a time event, or with announced = 0 a
     step event (completedIntegratorStep asks for it). -->
<fmiModelDescription fmiVersion="2.0" modelName="ball2" guid="{8c1d3f52-7a9e-4b6d-a0c4-2f5e6d7b8a09}"
                     description="bouncing ball, kicked once, Model Exchange only" generationTool="hand-written fixture"
                     variableNamingConvention="flat" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="ball2" canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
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
    <!-- 1 --><ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real unit="s"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact">
      <Real unit="m" start="1"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous">
      <Real unit="m/s" derivative="2"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="v" valueReference="3" causality="output" variability="continuous" initial="exact">
      <Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="der(v)" valueReference="4" causality="local" variability="continuous">
      <Real unit="m/s2" derivative="4"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.81"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="e" valueReference="6" causality="parameter" variability="tunable" initial="exact">
      <Real start="0.7" min="0" max="1"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="a" valueReference="7" causality="input" variability="continuous">
      <Real unit="m/s2" start="0"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="kick_time" valueReference="8" causality="parameter" variability="fixed"
                              initial="exact"><Real unit="s" start="0.8125"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="kick" valueReference="9" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="2"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="bounces" valueReference="10" causality="output" variability="discrete"
                               initial="exact"><Integer start="0"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="frozen" valueReference="11" causality="input" variability="discrete">
      <Integer start="0"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="announced" valueReference="12" causality="parameter" variability="fixed"
                               initial="exact"><Integer start="1" min="0" max="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="2" dependenciesKind="constant"/>
      <Unknown index="4" dependencies="4" dependenciesKind="constant"/>
      <Unknown index="11" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="4 12" dependenciesKind="dependent dependent"/>
      <Unknown index="5" dependencies="8 12" dependenciesKind="dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="4 12"/>
      <Unknown index="5" dependencies="6 8 12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written planner whose doStep misbehaves once the time reaches fail_at: how is chosen when it is compiled
     (MISBEHAVE: segfault, abort, exit, hang, stack), as a faulty FMU from another tool would. It holds the first
     waypoint and fits the shipped system as its planner. -->
<fmiModelDescription fmiVersion="2.0" modelName="misbehaving2" guid="{3d6c1f0a-7b2e-4c59-8a41-0f9e8d7c6b02}"
                     description="FMI 2.0 planner whose doStep crashes or hangs" generationTool="hand-written fixture"
                     variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="misbehaving2" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="an FMI call failed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.001"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="p_ref[1]" valueReference="0" causality="output" variability="continuous"
      description="the first waypoint, held">
      <Real unit="m"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="p_ref[2]" valueReference="1" causality="output" variability="continuous"
      description="the first waypoint, held">
      <Real unit="m"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="p_ref[3]" valueReference="2" causality="output" variability="continuous"
      description="the first waypoint, held">
      <Real unit="m"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="v_ref[1]" valueReference="3" causality="output" variability="continuous"
      description="zero: the reference is held">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="v_ref[2]" valueReference="4" causality="output" variability="continuous"
      description="zero: the reference is held">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="v_ref[3]" valueReference="5" causality="output" variability="continuous"
      description="zero: the reference is held">
      <Real unit="m/s"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="segment" valueReference="1" causality="output" variability="discrete"
      description="always 1">
      <Integer/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="done" valueReference="0" causality="output" variability="discrete"
      description="always true">
      <Boolean/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="n_waypoints" valueReference="0" causality="parameter" variability="fixed" initial="exact"
      description="rows of waypoints in use">
      <Integer start="4" min="1" max="4"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="speed" valueReference="6" causality="parameter" variability="fixed" initial="exact"
      description="unused">
      <Real unit="m/s" start="0.1" min="0"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="waypoints[1,1]" valueReference="7" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="-0.04"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="waypoints[1,2]" valueReference="8" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="waypoints[1,3]" valueReference="9" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.04"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="waypoints[2,1]" valueReference="10" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="-0.04"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="waypoints[2,2]" valueReference="11" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="waypoints[2,3]" valueReference="12" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.04"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="waypoints[3,1]" valueReference="13" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="-0.04"/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="waypoints[3,2]" valueReference="14" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="waypoints[3,3]" valueReference="15" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.04"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="waypoints[4,1]" valueReference="16" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="-0.04"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="waypoints[4,2]" valueReference="17" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.0"/></ScalarVariable>
    <!-- 22 --><ScalarVariable name="waypoints[4,3]" valueReference="18" causality="parameter" variability="fixed" initial="exact"
      description="the task; only the first row is used">
      <Real unit="m" start="0.04"/></ScalarVariable>
    <!-- 23 --><ScalarVariable name="fail_at" valueReference="19" causality="parameter" variability="fixed" initial="exact"
      description="the first doStep from this time on misbehaves, as MISBEHAVE says">
      <Real unit="s" start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

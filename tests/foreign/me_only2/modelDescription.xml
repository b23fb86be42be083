<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written stand-in for an FMI 2.0 FMU that another tool exported for Model Exchange only (no
     CoSimulation element): one continuous state x with der(x) = -k x. -->
<fmiModelDescription fmiVersion="2.0" modelName="me_only2" guid="{2e7a9d14-c3b5-4a68-8f90-5b4c3d2e1f04}"
                     description="exponential decay, Model Exchange only" generationTool="hand-written fixture"
                     variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="me_only2"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="an FMI call failed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" tolerance="1e-6"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real unit="s"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="exact">
      <Real start="1"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="der(x)" valueReference="2" causality="local" variability="continuous">
      <Real derivative="2"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="2" dependenciesKind="constant"/>
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="2" dependenciesKind="fixed"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="2 4"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written stand-in for an FMI 3.0 FMU that another tool exported for Model Exchange only (no
     CoSimulation element): one continuous state x with der(x) = -k x. -->
<fmiModelDescription fmiVersion="3.0" modelName="me_only3" instantiationToken="{5d8b1f26-e4c7-4b39-9a02-6c5d4e3f2a05}"
                     description="exponential decay, Model Exchange only" generationTool="hand-written fixture"
                     variableNamingConvention="flat">
  <ModelExchange modelIdentifier="me_only3"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="an FMI call failed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" tolerance="1e-6"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="x" valueReference="1" causality="output" variability="continuous" initial="exact" start="1"/>
    <Float64 name="der(x)" valueReference="2" causality="local" variability="continuous" derivative="1"/>
    <Float64 name="k" valueReference="3" causality="parameter" variability="fixed" unit="1/s" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="1" dependenciesKind="constant"/>
    <ContinuousStateDerivative valueReference="2" dependencies="1" dependenciesKind="fixed"/>
    <InitialUnknown valueReference="2" dependencies="1 3"/>
  </ModelStructure>
</fmiModelDescription>

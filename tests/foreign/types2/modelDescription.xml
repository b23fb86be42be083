<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written stand-in for an FMI 2.0 Co-Simulation FMU exported by another tool: every FMI 2.0 type, a
     declared unit with a scaled base unit, an enumeration type, an alias and a string parameter. Value references
     restart at 0 for each base type (Enumeration shares Integer's), as OpenModelica numbers them. -->
<fmiModelDescription fmiVersion="2.0" modelName="types2" guid="{6b0f3c1e-2d4a-4f57-9e83-1a2b3c4d5e02}"
                     description="FMI 2.0 pass-through of every variable type" generationTool="hand-written fixture"
                     variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="types2" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Length"><Real quantity="Length" unit="mm"/></SimpleType>
    <SimpleType name="Mode">
      <Enumeration>
        <Item name="Off" value="1"/>
        <Item name="Slow" value="2"/>
        <Item name="Fast" value="3"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="an FMI call failed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real unit="s"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="real_in" valueReference="1" causality="input" variability="continuous">
      <Real declaredType="Length" start="1.5"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="real_out" valueReference="2" causality="output" variability="continuous">
      <Real declaredType="Length"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="real_alias" valueReference="2" causality="output" variability="continuous"
                              description="alias of real_out">
      <Real declaredType="Length"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="scaled_out" valueReference="3" causality="output" variability="continuous"
                              description="gain * real_in">
      <Real declaredType="Length"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="time_out" valueReference="4" causality="output" variability="continuous"
                              description="the current communication time">
      <Real unit="s"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="spare_in" valueReference="5" causality="input" variability="continuous"
                              description="an input nothing reads">
      <Real start="7.5"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="gain" valueReference="6" causality="parameter" variability="fixed" initial="exact">
      <Real declaredType="Length" start="2"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="integer_in" valueReference="0" causality="input" variability="discrete">
      <Integer start="3"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="integer_out" valueReference="1" causality="output" variability="discrete">
      <Integer/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="counter" valueReference="2" causality="output" variability="discrete"
                               description="number of fmi2DoStep calls so far">
      <Integer/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="enum_in" valueReference="3" causality="input" variability="discrete">
      <Enumeration declaredType="Mode" start="2"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="enum_out" valueReference="4" causality="output" variability="discrete">
      <Enumeration declaredType="Mode"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="mode" valueReference="5" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Mode" start="1"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="mode_out" valueReference="6" causality="output" variability="discrete">
      <Enumeration declaredType="Mode"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="boolean_in" valueReference="0" causality="input" variability="discrete">
      <Boolean start="false"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="boolean_out" valueReference="1" causality="output" variability="discrete">
      <Boolean/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="string_in" valueReference="0" causality="input" variability="discrete">
      <String start="hello"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="string_out" valueReference="1" causality="output" variability="discrete">
      <String/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="label" valueReference="2" causality="parameter" variability="fixed" initial="exact">
      <String start="none"/></ScalarVariable>
    <!-- 21 --><ScalarVariable name="label_out" valueReference="3" causality="output" variability="discrete">
      <String/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="2" dependenciesKind="constant"/>
      <Unknown index="4" dependencies="2" dependenciesKind="constant"/>
      <Unknown index="5" dependencies="2" dependenciesKind="fixed"/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="10" dependencies="9" dependenciesKind="dependent"/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="13" dependencies="12" dependenciesKind="dependent"/>
      <Unknown index="15" dependencies=""/>
      <Unknown index="17" dependencies="16" dependenciesKind="dependent"/>
      <Unknown index="19" dependencies="18" dependenciesKind="dependent"/>
      <Unknown index="21" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3" dependencies="2"/>
      <Unknown index="4" dependencies="2"/>
      <Unknown index="5" dependencies="2 8"/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="10" dependencies="9"/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="13" dependencies="12"/>
      <Unknown index="15" dependencies="14"/>
      <Unknown index="17" dependencies="16"/>
      <Unknown index="19" dependencies="18"/>
      <Unknown index="21" dependencies="20"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>

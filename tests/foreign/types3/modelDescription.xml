<?xml version="1.0" encoding="UTF-8"?>
<!-- A hand-written stand-in for an FMI 3.0 Co-Simulation FMU exported by another tool: every FMI 3.0 base type,
     aliases, a Binary, a Clock nobody ticks, an array of a fixed size and arrays sized by a structural parameter,
     and Event Mode that a plain co-simulation importer leaves unused. Non-float inputs and outputs rely on the default variability (discrete). -->
<fmiModelDescription fmiVersion="3.0" modelName="types3" instantiationToken="{9c4e2a71-5b3d-4e8f-a0c6-7d1e2f3a4b03}"
                     description="FMI 3.0 pass-through of every variable type" generationTool="hand-written fixture"
                     variableNamingConvention="flat">
  <CoSimulation modelIdentifier="types3" canHandleVariableCommunicationStepSize="true" hasEventMode="true"
                mightReturnEarlyFromDoStep="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Position" quantity="Length" unit="m"/>
    <EnumerationType name="Mode">
      <Item name="Off" value="1"/>
      <Item name="Slow" value="2"/>
      <Item name="Fast" value="3"/>
    </EnumerationType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logStatusError" description="an FMI call failed"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="f64_in" valueReference="1" causality="input" declaredType="Position" start="0.5">
      <Alias name="demand" description="alias of f64_in"/>
    </Float64>
    <Float64 name="f64_out" valueReference="2" causality="output" declaredType="Position">
      <Alias name="position" description="alias of f64_out"/>
    </Float64>
    <Float32 name="f32_in" valueReference="3" causality="input" start="0.1"/>
    <Float32 name="f32_out" valueReference="4" causality="output"/>
    <Int8 name="i8_in" valueReference="5" causality="input" start="-5"/>
    <Int8 name="i8_out" valueReference="6" causality="output"/>
    <Int32 name="i32_in" valueReference="7" causality="input" start="-100000"/>
    <Int32 name="i32_out" valueReference="8" causality="output"/>
    <Int64 name="i64_in" valueReference="9" causality="input" start="1234567890123"/>
    <Int64 name="i64_out" valueReference="10" causality="output"/>
    <UInt64 name="u64_in" valueReference="11" causality="input" start="18446744073709551615"/>
    <UInt64 name="u64_out" valueReference="12" causality="output"/>
    <Boolean name="b_in" valueReference="13" causality="input" start="true"/>
    <Boolean name="b_out" valueReference="14" causality="output"/>
    <String name="s_in" valueReference="15" causality="input">
      <Start value="fmi3"/>
    </String>
    <String name="s_out" valueReference="16" causality="output"/>
    <Enumeration name="e_in" valueReference="17" causality="input" declaredType="Mode" start="3"/>
    <Enumeration name="e_out" valueReference="18" causality="output" declaredType="Mode"/>
    <Int32 name="counter" valueReference="19" causality="output" description="number of fmi3DoStep calls so far"/>
    <Float64 name="time_out" valueReference="20" causality="output" unit="s"
             description="the current communication time"/>
    <Binary name="blob_in" valueReference="21" causality="input" description="an input nothing reads">
      <Start value="0a0b"/>
    </Binary>
    <Binary name="blob_out" valueReference="22" causality="output" description="blob_in passed through"/>
    <Clock name="tick" valueReference="23" causality="input" intervalVariability="triggered"
           description="an input clock that nothing ticks"/>
    <String name="label" valueReference="24" causality="parameter" variability="fixed">
      <Start value="none"/>
    </String>
    <Float64 name="gain" valueReference="25" causality="parameter" variability="fixed" start="2"/>
    <Float64 name="scaled_out" valueReference="26" causality="output" description="gain * f64_in"/>
    <Float64 name="vec_in" valueReference="27" causality="input" start="1 2 3">
      <Dimension start="3"/>
    </Float64>
    <Float64 name="vec_out" valueReference="28" causality="output">
      <Dimension start="3"/>
    </Float64>
    <UInt64 name="n" valueReference="29" causality="structuralParameter" variability="fixed" start="3"
            description="the size of sized_in and sized_out"/>
    <Float64 name="sized_in" valueReference="30" causality="input" start="7 8 9">
      <Dimension valueReference="29"/>
    </Float64>
    <Float64 name="sized_out" valueReference="31" causality="output">
      <Dimension valueReference="29"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="1" dependenciesKind="constant"/>
    <Output valueReference="4" dependencies="3" dependenciesKind="constant"/>
    <Output valueReference="6" dependencies="5" dependenciesKind="dependent"/>
    <Output valueReference="8" dependencies="7" dependenciesKind="dependent"/>
    <Output valueReference="10" dependencies="9" dependenciesKind="dependent"/>
    <Output valueReference="12" dependencies="11" dependenciesKind="dependent"/>
    <Output valueReference="14" dependencies="13" dependenciesKind="dependent"/>
    <Output valueReference="16" dependencies="15" dependenciesKind="dependent"/>
    <Output valueReference="18" dependencies="17" dependenciesKind="dependent"/>
    <Output valueReference="19" dependencies=""/>
    <Output valueReference="20" dependencies=""/>
    <Output valueReference="22" dependencies="21" dependenciesKind="dependent"/>
    <Output valueReference="26" dependencies="1" dependenciesKind="fixed"/>
    <Output valueReference="28" dependencies="27" dependenciesKind="constant"/>
    <Output valueReference="31" dependencies="30" dependenciesKind="constant"/>
    <InitialUnknown valueReference="2" dependencies="1"/>
    <InitialUnknown valueReference="4" dependencies="3"/>
    <InitialUnknown valueReference="6" dependencies="5"/>
    <InitialUnknown valueReference="8" dependencies="7"/>
    <InitialUnknown valueReference="10" dependencies="9"/>
    <InitialUnknown valueReference="12" dependencies="11"/>
    <InitialUnknown valueReference="14" dependencies="13"/>
    <InitialUnknown valueReference="16" dependencies="15"/>
    <InitialUnknown valueReference="18" dependencies="17"/>
    <InitialUnknown valueReference="19" dependencies=""/>
    <InitialUnknown valueReference="20" dependencies=""/>
    <InitialUnknown valueReference="22" dependencies="21"/>
    <InitialUnknown valueReference="26" dependencies="1 25"/>
    <InitialUnknown valueReference="28" dependencies="27"/>
    <InitialUnknown valueReference="31" dependencies="30"/>
  </ModelStructure>
</fmiModelDescription>

<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="CGovernorServo" guid="{72095407-bba5-4577-9be7-652b86612cf7}" generationTool="hydrocosim fmus/c_governor (C99, FMI 2.0 headers of fmpy)" variableNamingConvention="structured" description="PID governor (u = -k_p x - k_i z - k_d dx/dt) and servomotor (dy/dt = (u - y)/T_y), or a piecewise-linear guide-vane closure law; written in C, same interface and algorithm as GovernorServo.fmu" author="hydrocosim" version="0.1.0" numberOfEventIndicators="0">
	<CoSimulation modelIdentifier="CGovernorServo" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="false" canSerializeFMUstate="false" canNotUseMemoryManagementFunctions="true" providesDirectionalDerivative="false"/>
	<UnitDefinitions>
		<Unit name="1">
			<BaseUnit/>
		</Unit>
		<Unit name="1/s">
			<BaseUnit s="-1"/>
		</Unit>
		<Unit name="pu">
			<BaseUnit/>
		</Unit>
		<Unit name="s">
			<BaseUnit s="1"/>
		</Unit>
	</UnitDefinitions>
	<LogCategories>
		<Category name="logStatusWarning" description="Log messages with fmi2Warning status."/>
		<Category name="logStatusDiscard" description="Log messages with fmi2Discard status."/>
		<Category name="logStatusError" description="Log messages with fmi2Error status."/>
		<Category name="logStatusFatal" description="Log messages with fmi2Fatal status."/>
		<Category name="logAll" description="Log all messages."/>
	</LogCategories>
	<ModelVariables>
		<ScalarVariable name="T_y" valueReference="0" description="Main servomotor time constant T_y (Eq. 6) [s; paper Table 1]" causality="parameter" variability="fixed">
			<Real start="0.02" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="k_p" valueReference="1" description="PID proportional gain k_p (Eq. 7) [1; paper Table 1]" causality="parameter" variability="fixed">
			<Real start="3.0" unit="1"/>
		</ScalarVariable>
		<ScalarVariable name="k_i" valueReference="2" description="PID integral gain k_i (Eq. 7) [1/s; paper Table 1]" causality="parameter" variability="fixed">
			<Real start="2.75" unit="1/s"/>
		</ScalarVariable>
		<ScalarVariable name="k_d" valueReference="3" description="PID derivative gain k_d (Eq. 7) [s; paper Table 1]" causality="parameter" variability="fixed">
			<Real start="3.0" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="formulation" valueReference="4" description="'deviation' (relative deviations, paper sections 3-4, Eq. 8) or 'per-unit' (large-signal per-unit values, section 5, Eq. 28)" causality="parameter" variability="fixed">
			<String start="deviation"/>
		</ScalarVariable>
		<ScalarVariable name="substep" valueReference="5" description="Maximum internal RK4 substep; each communication step is split into equal substeps no larger than this" causality="parameter" variability="fixed">
			<Real start="0.005" unit="s"/>
		</ScalarVariable>
		<ScalarVariable name="mode" valueReference="6" description="'pid': governor and servo in closed loop; 'law': opening follows closure_law (governor off, section 5)" causality="parameter" variability="fixed">
			<String start="pid"/>
		</ScalarVariable>
		<ScalarVariable name="closure_law" valueReference="7" description="Guide-vane closure law as 'time opening' points separated by ';' (time in s increasing, opening per unit in [0, 1]), linear between" causality="parameter" variability="fixed">
			<String start="0 1; 4 0.7; 20 0"/>
		</ScalarVariable>
		<ScalarVariable name="speed" valueReference="8" description="Rotational speed: deviation x or per-unit X of rated" causality="input">
			<Real start="0.0" unit="pu"/>
		</ScalarVariable>
		<ScalarVariable name="angular_acceleration" valueReference="9" description="Speed rate dx/dt, for the derivative action" causality="input">
			<Real start="0.0" unit="1/s"/>
		</ScalarVariable>
		<ScalarVariable name="opening" valueReference="10" description="Guide-vane opening: deviation y or per-unit Y of rated" causality="output" initial="exact">
			<Real start="0.0" unit="pu"/>
		</ScalarVariable>
		<ScalarVariable name="opening_rate" valueReference="11" description="Opening rate d(opening)/dt: (u - y)/T_y, or the closure law's slope (for input extrapolation by a master)" causality="output" initial="exact">
			<Real start="-0.0" unit="1/s"/>
		</ScalarVariable>
	</ModelVariables>
	<ModelStructure>
		<Outputs>
			<Unknown index="11" dependencies=""/>
			<Unknown index="12" dependencies="9 10"/>
		</Outputs>
	</ModelStructure>
</fmiModelDescription>

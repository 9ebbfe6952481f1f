<ServerManagerConfiguration>
  <ProxyGroup name="sources">
    <SourceProxy name="MarschnerLobb" class="vtkMarschnerLobbSource" label="Marschner-Lobb Signal">
      <Documentation short_help="The Marschner-Lobb volume test signal.">
        Samples the Marschner-Lobb signal (Marschner and Lobb 1994), the
        standard test of volume reconstruction, on a regular grid over
        [-1, 1]^3. Values lie in [0, 1].
      </Documentation>
      <IntVectorProperty name="Dimensions" command="SetDimensions" number_of_elements="3"
        default_values="41 41 41">
        <IntRangeDomain name="range" min="2 2 2"/>
        <Documentation>Grid points along each axis.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Frequency" command="SetFrequency" number_of_elements="1"
        default_values="6">
        <Documentation>The signal's frequency fM.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Alpha" command="SetAlpha" number_of_elements="1"
        default_values="0.25">
        <Documentation>The signal's modulation alpha.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="OutputScalarType" command="SetOutputScalarType"
        number_of_elements="1" default_values="10">
        <EnumerationDomain name="enum">
          <Entry value="10" text="float"/>
          <Entry value="11" text="double"/>
        </EnumerationDomain>
      </IntVectorProperty>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>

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

    <SourceProxy name="VolumeSceneReader" class="vtkVolumeSceneReader"
      label="Volume Scene Reader">
      <Documentation short_help="Reads the volume of a scene file (JSON).">
        Reads the volume that a scene file names (zfp, raw, legacy VTK, VTK
        XML image data, MetaImage, NRRD, NIfTI, an InVesalius project, or the
        Marschner-Lobb signal), with the scene file's geometry and checks,
        exactly as the command-line renderer apvRenderVolume reads it. Under
        several processes each reads its own piece (raw files read only the
        piece's slices). The scene's camera and transfer functions are not
        applied: render_scene.py does that.
      </Documentation>
      <StringVectorProperty name="FileName" command="SetFileName" number_of_elements="1"
        animateable="0">
        <FileListDomain name="files"/>
        <Documentation>The scene file (JSON, ../shared/docs/SCENES.md).</Documentation>
      </StringVectorProperty>
      <Hints>
        <ReaderFactory extensions="json" file_description="Volume Scene Files" />
      </Hints>
    </SourceProxy>

    <SourceProxy name="EntropyPatchReader" class="vtkEntropyPatchReader"
      label="Entropy Patch Reader">
      <Documentation short_help="Reads stored entropy patches, each process its own.">
        Reads patches stored by the Entropy Patch Writer (or by
        apvRenderVolume --write-patches). Every process reads the metadata
        (entropies, costs, extents) first, assigns the patches as the
        partitioner would, and reads its own share only; any number of
        processes can read patches written by any other number.
      </Documentation>
      <StringVectorProperty name="FileName" command="SetFileName" number_of_elements="1"
        animateable="0">
        <FileListDomain name="files"/>
        <Documentation>The patch index (NAME.patches.json).</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="AssignmentMethod" command="SetAssignmentMethod"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Paper"/>
          <Entry value="1" text="Contiguous"/>
          <Entry value="2" text="Round robin"/>
          <Entry value="3" text="Longest processing time"/>
        </EnumerationDomain>
        <Documentation>How the patches are dealt to the processes (as in the
        Entropy Partitioner).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="CostEstimate" command="SetCostEstimate"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Entropy"/>
          <Entry value="1" text="Adaptive samples"/>
        </EnumerationDomain>
        <Documentation>The cost the assignment balances: the stored entropy,
        or the stored calibrated estimate (adaptive samples along fixed rays),
        when the patches were written with it.</Documentation>
      </IntVectorProperty>
      <Hints>
        <ReaderFactory extensions="patches.json" file_description="Entropy Patch Files" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>

  <ProxyGroup name="filters">
    <SourceProxy name="EntropyPartitioner" class="vtkEntropyPartitioner"
      label="Entropy Partitioner">
      <Documentation short_help="Cuts a volume into patches and balances them over the processes by entropy.">
        Cuts image data into patches (a lattice of Patch Size cells per axis,
        or Number Of Patches bricks), measures each patch's entropy (bits, a
        histogram of the selected array over the global finite range), keeps
        it as metadata on each patch and in the output's field data, and
        hands the patches to the processes so that their sampling work is
        balanced (Wang et al.'s static load balancing). The output, a
        partitioned dataset of the patches each process holds, renders with
        the Adaptive Preintegrated Volume representation, which then uses its
        own distributed compositing. Input may also be a partitioned or
        multiblock dataset of image patches.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources"/>
          <Group name="filters"/>
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type" composite_data_supported="1">
          <DataType value="vtkImageData"/>
          <DataType value="vtkPartitionedDataSet"/>
          <DataType value="vtkMultiBlockDataSet"/>
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" number_of_components="1"/>
        <Documentation>Image data, or patches of image data.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Scalars"
        command="SetInputArrayToProcess" number_of_elements="5" element_types="0 0 0 0 2"
        animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array whose entropy is measured.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="PatchSize" command="SetPatchSize" number_of_elements="1"
        default_values="32">
        <IntRangeDomain name="range" min="1"/>
        <Documentation>Cells per axis of the lattice that cuts image input
        into patches (the paper's bricks).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfPatches" command="SetNumberOfPatches"
        number_of_elements="1" default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0"/>
        <Documentation>When positive, cut image input into exactly this many
        lattice bricks instead of using Patch Size.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="AssignmentMethod" command="SetAssignmentMethod"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Paper"/>
          <Entry value="1" text="Contiguous"/>
          <Entry value="2" text="Round robin"/>
          <Entry value="3" text="Longest processing time"/>
        </EnumerationDomain>
        <Documentation>Paper: patches sorted by cost, dealt in rounds to the
        least loaded processes (the paper's). Contiguous: equal-count runs of
        consecutive patches (the baseline). Round robin. Longest processing
        time: each patch, costliest first, to the least loaded
        process.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="CostEstimate" command="SetCostEstimate" number_of_elements="1"
        default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Entropy"/>
          <Entry value="1" text="Adaptive samples"/>
        </EnumerationDomain>
        <Documentation>What the assignment balances: the histogram entropy
        (the paper's), or a calibrated estimate, the adaptive samples along a
        fixed family of rays through each patch (slower to measure, closer to
        the rendering cost).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="MeasureAdaptiveSamples" command="SetMeasureAdaptiveSamples"
        number_of_elements="1" default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool"/>
        <Documentation>Measure the calibrated estimate also when the entropy
        is the cost, to store it with the patches.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfBins" command="SetNumberOfBins" number_of_elements="1"
        default_values="256" panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="16777216"/>
        <Documentation>Histogram bins of the entropy.</Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="Adaptive Volume"/>
      </Hints>
    </SourceProxy>
  </ProxyGroup>

  <ProxyGroup name="writers">
    <WriterProxy name="EntropyPatchWriter" class="vtkEntropyPatchWriter"
      label="Entropy Patch Writer" supports_parallel="1">
      <Documentation short_help="Stores patches with their entropy metadata.">
        Stores the Entropy Partitioner's patches (each as inline-binary VTK
        XML image data), a partitioned collection for ParaView, and the patch
        index with the metadata that the Entropy Patch Reader assigns from.
        Every process writes the patches it holds; the write is atomic.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection" panel_visibility="never">
        <DataTypeDomain name="input_type" composite_data_supported="1">
          <DataType value="vtkPartitionedDataSet"/>
        </DataTypeDomain>
      </InputProperty>
      <StringVectorProperty name="FileName" command="SetFileName" number_of_elements="1"
        panel_visibility="never">
        <Documentation>The patch index to write (NAME.patches.json).</Documentation>
      </StringVectorProperty>
      <Hints>
        <WriterFactory extensions="json" file_description="Entropy Patch Files (NAME.patches.json)"/>
      </Hints>
    </WriterProxy>
  </ProxyGroup>

  <!-- The rendering mode. A representation type of its own, not an entry of
       the Volume representation's "Volume Rendering Mode": that list is
       vtkSmartVolumeMapper's modes, which a plugin cannot extend, while a
       representation type is ParaView 5.11's documented extension point
       (as the NVIDIA IndeX plugin does). The proxy inherits every property
       of ParaView's own volume representation, so that the colour map, the
       opacity editor and the panels work as they do for "Volume". -->
  <ProxyGroup name="representations">
    <RepresentationProxy name="AdaptivePreintegratedVolumeRepresentation"
      class="vtkAdaptivePreintegratedVolumeRepresentation"
      processes="client|renderserver|dataserver"
      si_class="vtkSIProxy"
      base_proxygroup="representations"
      base_proxyname="UniformGridVolumeRepresentation">
      <Documentation>
        Volume rendering of image data (and of partitioned or multiblock
        image data) with vtkAdaptivePreintegratedVolumeMapper: samples at the
        extremal points of the trilinear field, composited through a
        preintegration table; in parallel, ordered sample packages composited
        by the mapper itself.
      </Documentation>
      <!-- override: the base takes one image only; this one also composite
           data of image blocks. -->
      <InputProperty name="Input" command="SetInputConnection" override="1">
        <DataTypeDomain name="input_type" composite_data_supported="1">
          <DataType value="vtkImageData"/>
        </DataTypeDomain>
        <InputArrayDomain name="input_array_any" attribute_type="any"/>
        <Documentation>Set the input to the representation.</Documentation>
      </InputProperty>
      <IntVectorProperty name="SamplingMethod" command="SetSamplingMethod"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Adaptive (extremal points)"/>
          <Entry value="1" text="Uniform"/>
        </EnumerationDomain>
        <Documentation>Adaptive: sampling points at the extremal points of
        the trilinear field along each ray, merged where the error bound
        allows (the paper's method). Uniform: equidistant samples every
        Sample Distance.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="SampleDistance" command="SetSampleDistance"
        number_of_elements="1" default_values="0">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Uniform sampling: the distance between samples in
        world units; 0 means half the smallest voxel edge.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="MergeCriterion" command="SetMergeCriterion"
        number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Paper (depth, count, value range)"/>
          <Entry value="1" text="Error bounded"/>
        </EnumerationDomain>
        <Documentation>Adaptive sampling: how intervals between extremal
        points are merged. Error bounded keeps a sample only where a bound on
        the error of the linear ramp that preintegration assumes needs
        it.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="ToleranceError" command="SetToleranceError"
        number_of_elements="1" default_values="0.0001">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Error-bounded merging: the largest bound on the error
        of a merged interval's optical depth, per smallest voxel edge. Larger
        is faster and less accurate.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="ToleranceDepth" command="SetToleranceDepth"
        number_of_elements="1" default_values="4">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>The longest merged interval, in smallest voxel
        edges.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ToleranceNumber" command="SetToleranceNumber"
        number_of_elements="1" default_values="8">
        <IntRangeDomain name="range" min="1"/>
        <Documentation>The most cell intervals merged into one.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="ToleranceRange" command="SetToleranceRange"
        number_of_elements="1" default_values="0.015625">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Paper merging: the largest change of the scalar over
        one merged interval, as a fraction of the scalar range.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="MergeTransparentIntervals" command="SetMergeTransparentIntervals"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>Merge intervals whose values are all fully
        transparent (exact: they composite to nothing).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="TransferFunctionSize" command="SetTransferFunctionSize"
        number_of_elements="1" default_values="256">
        <IntRangeDomain name="range" min="2" max="4096"/>
        <Documentation>Entries of the discretised transfer functions: the
        preintegration table's scalar axes.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="DepthSlices" command="SetDepthSlices"
        number_of_elements="1" default_values="0">
        <IntRangeDomain name="range" min="0" max="1024"/>
        <Documentation>Slices of the table's logarithmic depth axis; 0 picks
        the mode's default (64 paper, 16 improved).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="QuantizationMode" command="SetQuantizationMode"
        number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Paper"/>
          <Entry value="1" text="Improved"/>
        </EnumerationDomain>
        <Documentation>Depth quantization of the table: the paper's nearest
        slice, or exact opacity at any depth with the colour interpolated
        between slices.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PreintegrationMode" command="SetPreintegrationMode"
        number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Paper"/>
          <Entry value="1" text="Accurate"/>
        </EnumerationDomain>
        <Documentation>How the table is integrated: the paper's formula with
        its opacity correction, or the emission-absorption integral of a
        linear ramp.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="FractionalLookup" command="SetFractionalLookup"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>Look the table up at the unquantized scalars
        (bilinear): unbiased for rays cut into many short
        segments.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="CompositingMethod" command="SetCompositingMethod"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Preintegrated"/>
          <Entry value="1" text="Post-classification"/>
        </EnumerationDomain>
        <Documentation>Segments through the preintegration table, or
        classified at their front as VTK's ray casters do (no
        table).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PatchSize" command="SetPatchSize"
        number_of_elements="1" default_values="8">
        <IntRangeDomain name="range" min="1" max="4096"/>
        <Documentation>Cells per patch along each axis: the unit of sample
        packages and of empty-space skipping.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="EarlyTerminationOpacity" command="SetEarlyTerminationOpacity"
        number_of_elements="1" default_values="0.999">
        <DoubleRangeDomain name="range" min="0" max="1"/>
        <Documentation>A ray stops once its opacity reaches this
        value.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="NumberOfThreads" command="SetNumberOfThreads"
        number_of_elements="1" default_values="0">
        <IntRangeDomain name="range" min="0" max="1024"/>
        <Documentation>Threads per process; 0 uses the cores, shared among
        the processes on one node.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="DistributedCompositing" command="SetDistributedCompositing"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Automatic"/>
          <Entry value="1" text="Ordered packages"/>
          <Entry value="2" text="Images"/>
        </EnumerationDomain>
        <Documentation>In parallel: whole images when every process's blocks
        form one box, ordered sample packages to the image tiles' owners
        otherwise (Automatic); or always packages (the paper's); or images
        (an error unless every process is one box).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PackageMode" command="SetPackageMode"
        number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Samples"/>
          <Entry value="1" text="Fragments"/>
        </EnumerationDomain>
        <Documentation>Ordered packages: send the samples to the tile owner
        (the paper's), or composite each package where it is sampled and
        send one fragment.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="InteractiveSampling" command="SetInteractiveSampling"
        number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>While the view is rotated (ParaView's LOD renders, for
        data above the view's LOD threshold), sample uniformly every
        Interactive Sample Distance voxels; the still render afterwards
        restores the chosen sampling.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="InteractiveSampleDistance"
        command="SetInteractiveSampleDistance" number_of_elements="1" default_values="2">
        <DoubleRangeDomain name="range" min="0.01" max="1000"/>
        <Documentation>Interactive sampling: the distance between samples, in
        smallest voxel edges.</Documentation>
      </DoubleVectorProperty>
    </RepresentationProxy>

    <Extension name="UniformGridRepresentation">
      <RepresentationType subproxy="AdaptivePreintegratedVolumeRepresentation"
        text="Adaptive Preintegrated Volume"/>
      <SubProxy>
        <Proxy name="AdaptivePreintegratedVolumeRepresentation"
          proxygroup="representations"
          proxyname="AdaptivePreintegratedVolumeRepresentation"/>
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input"/>
          <Exception name="Visibility"/>
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Adaptive Preintegrated Volume" panel_visibility="advanced">
            <Property name="SamplingMethod"/>
            <Property name="SampleDistance"/>
            <Property name="MergeCriterion"/>
            <Property name="ToleranceError"/>
            <Property name="ToleranceDepth"/>
            <Property name="ToleranceNumber"/>
            <Property name="ToleranceRange"/>
            <Property name="MergeTransparentIntervals"/>
            <Property name="TransferFunctionSize"/>
            <Property name="DepthSlices"/>
            <Property name="QuantizationMode"/>
            <Property name="PreintegrationMode"/>
            <Property name="FractionalLookup"/>
            <Property name="CompositingMethod"/>
            <Property name="PatchSize" exposed_name="VolumePatchSize"/>
            <Property name="EarlyTerminationOpacity"/>
            <Property name="NumberOfThreads" exposed_name="VolumeNumberOfThreads"/>
            <Property name="DistributedCompositing"/>
            <Property name="PackageMode"/>
            <Property name="InteractiveSampling"/>
            <Property name="InteractiveSampleDistance"/>
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                property="Representation" value="Adaptive Preintegrated Volume"/>
            </Hints>
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>

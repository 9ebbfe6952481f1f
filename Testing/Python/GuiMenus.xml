<?xml version="1.0" ?>
<!-- Played by the ParaView GUI (ParaView.GUIMenus): the plugin's source
     from Sources > Alphabetical, the Entropy Partitioner from Filters >
     Alphabetical, its output coloured by the point array and shown as
     "Adaptive Preintegrated Volume" from the representation toolbar. Any
     menu entry or toolbar item missing fails the playback. -->
<pqevents>
  <pqevent object="pqClientMainWindow/menubar" command="activate" arguments="menuSources" />
  <pqevent object="pqClientMainWindow/menubar/menuSources/Alphabetical" command="activate" arguments="MarschnerLobb" />
  <pqevent object="pqClientMainWindow/propertiesDock/propertiesPanel/Accept" command="activate" arguments="" />
  <pqevent object="pqClientMainWindow/menubar" command="activate" arguments="menuFilters" />
  <pqevent object="pqClientMainWindow/menubar/menuFilters/Alphabetical" command="activate" arguments="EntropyPartitioner" />
  <pqevent object="pqClientMainWindow/propertiesDock/propertiesPanel/Accept" command="activate" arguments="" />
  <pqevent object="pqClientMainWindow/variableToolbar/displayColor/Variables" command="activated" arguments="MarschnerLobb" />
  <pqevent object="pqClientMainWindow/representationToolbar/displayRepresentation/comboBox" command="activated" arguments="Adaptive Preintegrated Volume" />
</pqevents>

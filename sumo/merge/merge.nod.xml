<?xml version="1.0" encoding="UTF-8"?>
<!-- Freeway on-ramp merge with a weaving bottleneck (see README.md beside this file).
     Mainline runs along y = 0 from west to east; the on-ramp joins at F from the south-west,
     the off-ramp leaves at G to the south-east. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
       xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="A"  x="0.0"    y="0.0"   type="priority"/>
    <node id="B"  x="45.8"   y="0.0"   type="priority"/>
    <node id="C"  x="246.1"  y="0.0"   type="priority"/>
    <node id="D"  x="443.0"  y="0.0"   type="priority"/>
    <node id="E"  x="644.3"  y="0.0"   type="priority"/>
    <node id="F"  x="845.8"  y="0.0"   type="priority"/>
    <node id="G"  x="974.7"  y="0.0"   type="priority"/>
    <node id="H"  x="1174.8" y="0.0"   type="priority"/>
    <node id="I"  x="1376.5" y="0.0"   type="priority"/>
    <node id="R1" x="307.3"  y="-40.0" type="priority"/>
    <node id="R2" x="649.2"  y="-40.0" type="priority"/>
    <node id="O1" x="1172.0" y="-40.0" type="priority"/>
    <node id="O2" x="1278.3" y="-40.0" type="priority"/>
</nodes>

<?xml version="1.0" encoding="UTF-8"?>
<!-- A four-lane freeway whose leftmost lane ends at H (see README.md beside this file). -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
       xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="B" x="0.0"    y="0.0" type="priority"/>
    <node id="C" x="100.0"  y="0.0" type="priority"/>
    <node id="D" x="400.0"  y="0.0" type="priority"/>
    <node id="E" x="600.0"  y="0.0" type="priority"/>
    <node id="F" x="800.0"  y="0.0" type="priority"/>
    <node id="G" x="1000.0" y="0.0" type="priority"/>
    <node id="H" x="1200.0" y="0.0" type="priority"/>
    <node id="I" x="1400.0" y="0.0" type="priority"/>
    <node id="J" x="1700.0" y="0.0" type="priority"/>
</nodes>

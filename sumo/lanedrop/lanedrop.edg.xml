<?xml version="1.0" encoding="UTF-8"?>
<!-- Four lanes to H, three after it: m7 (MA) is where the leftmost lane (3) ends. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
       xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="m2" from="B" to="C" type="motorway" numLanes="4" length="100.0"/>
    <edge id="m3" from="C" to="D" type="motorway" numLanes="4" length="300.0"/>
    <edge id="m4" from="D" to="E" type="motorway" numLanes="4" length="200.0"/>
    <edge id="m5" from="E" to="F" type="motorway" numLanes="4" length="200.0"/>
    <edge id="m6" from="F" to="G" type="motorway" numLanes="4" length="200.0"/>
    <edge id="m7" from="G" to="H" type="motorway" numLanes="4" length="200.0"/>
    <edge id="m8" from="H" to="I" type="motorway" numLanes="3" length="200.0"/>
    <edge id="m9" from="I" to="J" type="motorway" numLanes="3" length="300.0"/>
</edges>

<?xml version="1.0" encoding="UTF-8"?>
<!-- Lane connections at the merge (F) and the diverge (G); SUMO lane 0 is the rightmost.
     Every other joint connects lane i to lane i (netconvert's default for equal lane counts). -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <!-- merge: the on-ramp becomes m7's acceleration lane 0, the mainline shifts left -->
    <connection from="rin3" to="m7" fromLane="0" toLane="0"/>
    <connection from="m6" to="m7" fromLane="0" toLane="1"/>
    <connection from="m6" to="m7" fromLane="1" toLane="2"/>
    <connection from="m6" to="m7" fromLane="2" toLane="3"/>
    <connection from="m6" to="m7" fromLane="3" toLane="4"/>
    <connection from="m6" to="m7" fromLane="4" toLane="5"/>
    <!-- diverge: lanes 0 and 1 feed the off-ramp, lanes 1..5 continue as m8's 0..4 -->
    <connection from="m7" to="rout1" fromLane="0" toLane="0"/>
    <connection from="m7" to="rout1" fromLane="1" toLane="0"/>
    <connection from="m7" to="m8" fromLane="1" toLane="0"/>
    <connection from="m7" to="m8" fromLane="2" toLane="1"/>
    <connection from="m7" to="m8" fromLane="3" toLane="2"/>
    <connection from="m7" to="m8" fromLane="4" toLane="3"/>
    <connection from="m7" to="m8" fromLane="5" toLane="4"/>
</connections>

<?xml version="1.0" encoding="UTF-8"?>
<!-- The lane drop: m7's lanes 0-2 continue, its leftmost lane 3 has no successor, so its
     vehicles must change lanes before H. Every other joint connects lane i to lane i. -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
             xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <connection from="m7" to="m8" fromLane="0" toLane="0"/>
    <connection from="m7" to="m8" fromLane="1" toLane="1"/>
    <connection from="m7" to="m8" fromLane="2" toLane="2"/>
</connections>

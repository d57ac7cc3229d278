<?xml version="1.0" encoding="UTF-8"?>
<!-- Lengths are set explicitly so that the built lanes have the scenario's lengths
     whatever room netconvert gives the junctions. The ramps' shapes end parallel to the
     mainline, level with m7's acceleration lane 0 (16 m right of the mainline's left edge),
     so that the merge and diverge junctions sit at their nodes. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
       xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="m2"    from="A"  to="B"  type="motorway" numLanes="5" length="45.8"/>
    <edge id="m3"    from="B"  to="C"  type="motorway" numLanes="5" length="200.3"/>
    <edge id="m4"    from="C"  to="D"  type="motorway" numLanes="5" length="196.9"/>
    <edge id="m5"    from="D"  to="E"  type="motorway" numLanes="5" length="201.3"/>
    <edge id="m6"    from="E"  to="F"  type="motorway" numLanes="5" length="201.5"/>
    <edge id="m7"    from="F"  to="G"  type="motorway" numLanes="6" length="128.9"/>
    <edge id="m8"    from="G"  to="H"  type="motorway" numLanes="5" length="200.1"/>
    <edge id="m9"    from="H"  to="I"  type="motorway" numLanes="5" length="201.7"/>
    <edge id="rin2"  from="R1" to="R2" type="motorway_link" numLanes="1" length="341.9"/>
    <edge id="rin3"  from="R2" to="F"  type="motorway_link" numLanes="1" length="196.6"
          shape="649.2,-40.0 785.8,-16.0 845.8,-16.0"/>
    <edge id="rout1" from="G"  to="O1" type="motorway_link" numLanes="1" length="201.3"
          shape="974.7,-16.0 1034.7,-16.0 1172.0,-40.0"/>
    <edge id="rout2" from="O1" to="O2" type="motorway_link" numLanes="1" length="106.3"/>
</edges>

# The paper's on-ramp merge (docs/SCENARIO.md): five mainline lanes controlled in DSA (m5),
# the on-ramp (rin*) joining in MA (m7), an off-ramp (rout*) after it. A road file
# (docs/guide/roads.md): the package reads this one as it reads a user's.
name: merge
network:
  nodes: merge.nod.xml
  edges: merge.edg.xml
  connections: merge.con.xml
  types: merge.typ.xml
vehicle_types: merge.vtypes.xml
heavy_types: [type1, type2]
# the state areas in state order: upstream (MI), controlled (DSA), acceleration (AA), the
# on-ramp's last edge (RI), the merge (MA, the bottleneck)
areas:
  MI: [m4]
  DSA: [m5]
  AA: [m6]
  RI: [rin3]
  MA: [m7]
controlled_area: DSA
bottleneck_area: MA
throughput_edges: [m8, rout1]
demand:
  origins:
    - name: mainline
      hourly_volumes: [3999, 7236, 6429, 6702, 6406]
      routes:
        - {name: M2M, edges: [m2, m3, m4, m5, m6, m7, m8, m9], share: 0.75}
        - {name: M2Off, edges: [m2, m3, m4, m5, m6, m7, rout1, rout2], share: 0.25}
    - name: onramp
      hourly_volumes: [480, 1153, 1129, 1176, 1095]
      routes:
        - {name: On2M, edges: [rin2, rin3, m7, m8, m9], share: 1.0}
  onramp_origin: onramp
  offramp_route: M2Off

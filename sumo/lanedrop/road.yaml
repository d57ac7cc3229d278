# A four-to-three lane drop (README.md beside this file): the leftmost lane ends at the end
# of MA (m7). A road file (docs/guide/roads.md): the package reads this one as it reads a user's.
name: lanedrop
network:
  nodes: lanedrop.nod.xml
  edges: lanedrop.edg.xml
  connections: lanedrop.con.xml
  types: lanedrop.typ.xml
vehicle_types: ../merge/merge.vtypes.xml
heavy_types: [type1, type2]
areas:
  MI: [m4]
  DSA: [m5]
  AA: [m6]
  MA: [m7]
controlled_area: DSA
bottleneck_area: MA
throughput_edges: [m8]
demand:
  origins:
    - name: mainline
      hourly_volumes: [3600, 6300, 5900, 6100, 5800]
      routes:
        - {name: M2M, edges: [m2, m3, m4, m5, m6, m7, m8, m9], share: 1.0}

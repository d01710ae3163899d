<!-- The 20 mm round peg as an MJCF part (examples/parts/make_parts.py). The file's frame
     is the part's: origin at the tip's centre (the tool point), +z toward the flange. -->
<mujoco model="peg">
  <asset><mesh name="peg_look" file="round_peg.stl" scale="0.001 0.001 0.001"/></asset>
  <worldbody>
    <body name="peg">
      <geom name="shaft" type="cylinder" size="0.01 0.025" pos="0 0 0.025" density="2700" group="3"/>
      <geom name="look" type="mesh" mesh="peg_look" contype="0" conaffinity="0" group="1" density="0"
            rgba="0.75 0.75 0.8 1"/>
    </body>
  </worldbody>
</mujoco>

<?xml version="1.0" encoding="utf-8"?>
<!-- The default Cornell box with its tall block made a mirror and the short
     one glass, rendered with BSDF sampling only: a homework XML gains an
     integrator and material overrides without leaving XML. -->
<camera type="perspective" width="512" height="512" fovy="39.3077">
	<eye x="278.0" y="273.0" z="-800.0"/>
	<lookat x="278.0" y="273.0" z="-799.0"/>
	<up x="0.0" y="1.0" z="0.0"/>
</camera>
<render spp="64" max_depth="8"/>
<integrator type="path">
	<string name="strategy" value="mis"/>
	<integer name="max_depth" value="8"/>
</integrator>
<material name="chrome" type="mirror">
	<rgb name="reflectance" value="0.9 0.9 0.9"/>
</material>
<material name="glass" type="dielectric">
	<float name="eta" value="1.5"/>
</material>
<shape type="obj" filename="../datasets/cornell-box/cornell-box.obj">
	<override mtl="TallBlock" material="chrome"/>
	<override mtl="ShortBlock" material="glass"/>
</shape>
<light mtlname="Light" radiance="34.0, 24.0, 8.0"/>

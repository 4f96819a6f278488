<?xml version="1.0" encoding="utf-8"?>
<!-- The same scene as cornell-box.ron, in native XML tags. -->
<camera type="perspective" width="512" height="512" fovy="39.3077">
	<eye x="278.0" y="273.0" z="-800.0"/>
	<lookat x="278.0" y="273.0" z="-799.0"/>
	<up x="0.0" y="1.0" z="0.0"/>
</camera>
<render spp="64" max_depth="5"/>
<shape type="obj" filename="../datasets/cornell-box/cornell-box.obj"/>
<light mtlname="Light" radiance="34.0, 24.0, 8.0"/>

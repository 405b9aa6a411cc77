<?xml version="1.0" encoding="utf-8"?>
<!-- The Cornell box of scene.json as a Mitsuba 3 scene: one obj shape per
     object of cornell.obj (split into xml/ by tools/split_obj_groups.py),
     the albedos of cornell.mtl as twosided diffuse bsdfs, the same camera
     and point light. The training regions are in scene.rrf.json. -->
<scene version="3.0.0">
	<sensor type="perspective">
		<float name="fov" value="39.3077"/>
		<string name="fov_axis" value="y"/>
		<transform name="to_world">
			<lookat origin="0, 0, 3.9" target="0, 0, 0" up="0, 1, 0"/>
		</transform>
		<sampler type="independent">
			<integer name="sample_count" value="64"/>
		</sampler>
		<film type="hdrfilm">
			<integer name="width" value="96"/>
			<integer name="height" value="96"/>
			<rfilter type="box"/>
		</film>
	</sensor>

	<bsdf type="twosided" id="white">
		<bsdf type="diffuse">
			<rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/>
		</bsdf>
	</bsdf>
	<bsdf type="twosided" id="red">
		<bsdf type="diffuse">
			<rgb name="reflectance" value="0.570068, 0.0430135, 0.0443706"/>
		</bsdf>
	</bsdf>
	<bsdf type="twosided" id="green">
		<bsdf type="diffuse">
			<rgb name="reflectance" value="0.105421, 0.37798, 0.076425"/>
		</bsdf>
	</bsdf>

	<shape type="obj" id="floor">
		<string name="filename" value="xml/floor.obj"/>
		<ref id="white"/>
	</shape>
	<shape type="obj" id="ceiling">
		<string name="filename" value="xml/ceiling.obj"/>
		<ref id="white"/>
	</shape>
	<shape type="obj" id="back">
		<string name="filename" value="xml/back.obj"/>
		<ref id="white"/>
	</shape>
	<shape type="obj" id="red-wall">
		<string name="filename" value="xml/red-wall.obj"/>
		<ref id="red"/>
	</shape>
	<shape type="obj" id="green-wall">
		<string name="filename" value="xml/green-wall.obj"/>
		<ref id="green"/>
	</shape>
	<shape type="obj" id="large-box">
		<string name="filename" value="xml/large-box.obj"/>
		<ref id="white"/>
	</shape>
	<shape type="obj" id="small-box">
		<string name="filename" value="xml/small-box.obj"/>
		<ref id="white"/>
	</shape>

	<emitter type="point">
		<point name="position" value="0.2, 0.55, 0.1"/>
		<rgb name="intensity" value="10, 10, 10"/>
	</emitter>
</scene>

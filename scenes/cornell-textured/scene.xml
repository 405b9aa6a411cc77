<?xml version="1.0" encoding="utf-8"?>
<!-- The Cornell box of ../cornell/scene.xml with a textured floor: a
     bitmap checker (textures/checker.png, made by tools/make_checker_png.py)
     as the floor's diffuse reflectance, repeated twice across it by the
     texture coordinates of floor.obj. The other shapes are ../cornell's.
     It has no emitter, so that a comparison adds exactly one; the point
     light of ../cornell is in scene.rrf.json with the training regions. -->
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

	<texture type="bitmap" id="checker">
		<string name="filename" value="textures/checker.png"/>
	</texture>
	<bsdf type="twosided" id="floor-checker">
		<bsdf type="diffuse">
			<ref name="reflectance" id="checker"/>
		</bsdf>
	</bsdf>

	<shape type="obj" id="floor">
		<string name="filename" value="floor.obj"/>
		<ref id="floor-checker"/>
	</shape>
	<shape type="obj" id="ceiling">
		<string name="filename" value="../cornell/xml/ceiling.obj"/>
		<ref id="white"/>
	</shape>
	<shape type="obj" id="back">
		<string name="filename" value="../cornell/xml/back.obj"/>
		<ref id="white"/>
	</shape>
	<shape type="obj" id="red-wall">
		<string name="filename" value="../cornell/xml/red-wall.obj"/>
		<ref id="red"/>
	</shape>
	<shape type="obj" id="green-wall">
		<string name="filename" value="../cornell/xml/green-wall.obj"/>
		<ref id="green"/>
	</shape>
	<shape type="obj" id="large-box">
		<string name="filename" value="../cornell/xml/large-box.obj"/>
		<ref id="white"/>
	</shape>
	<shape type="obj" id="small-box">
		<string name="filename" value="../cornell/xml/small-box.obj"/>
		<ref id="white"/>
	</shape>
</scene>

<scene version="3.0.0">
    <default name="w" value="64"/>
    <integrator type="path"/>
    <sensor type="perspective">
        <float name="fov" value="45"/>
        <string name="fov_axis" value="diagonal"/>
        <transform name="to_world">
            <lookat origin="0, 1, 5" target="0, 1, 0" up="0, 1, 0"/>
            <rotate x="0" y="1" z="0" angle="5"/>
        </transform>
        <film type="hdrfilm">
            <integer name="width" value="$w"/>
            <integer name="height" value="48"/>
        </film>
    </sensor>
    <bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.7"/></bsdf></bsdf>
    <bsdf type="conductor" id="mirror"/>
    <bsdf type="dielectric" id="glass"><string name="int_ior" value="bk7"/></bsdf>
    <bsdf type="plastic" id="plastic"/>
    <bsdf type="roughplastic" id="rough"><float name="alpha" value="0.3"/><string name="distribution" value="ggx"/></bsdf>
    <shape type="rectangle" id="floor">
        <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
        <ref id="white"/>
    </shape>
    <shape type="cube"><transform name="to_world"><scale x="0.3" y="0.5" z="0.3"/><translate value="1 0.5 0"/></transform><ref id="rough"/></shape>
    <shape type="sphere"><point name="center" x="-1" y="0.5" z="0"/><float name="radius" value="0.5"/><ref id="glass"/></shape>
    <shape type="sphere"><transform name="to_world"><matrix value="0.4 0 0 0 0 0.4 0 0.4 0 0 0.4 1 0 0 0 1"/></transform><ref id="mirror"/></shape>
    <shape type="obj"><string name="filename" value="scenes/meshes/icosahedron.obj"/><boolean name="face_normals" value="true"/><ref id="plastic"/></shape>
    <shape type="rectangle">
        <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="90"/><translate y="3"/></transform>
        <emitter type="area"><rgb name="radiance" value="10, 9, 8"/></emitter>
    </shape>
    <emitter type="point"><point name="position" value="0, 2, 2"/><spectrum name="intensity" value="3"/></emitter>
</scene>

<?xml version="1.0" encoding="utf-8"?>
<!-- scenes/cornell.yaml written by hand as a Mitsuba 3 scene, for the cross-check of the
     reference path tracer (tests/bench/mitsuba_crosscheck.py; docs/PERFORMANCE.md).

     Conventions matched to apm-engine (docs/SCENE_FORMAT.md):
     - A quad is corner + u edge1 + v edge2, u, v in [0, 1], facing cross(edge1, edge2).
       Mitsuba's rectangle is [-1, 1]^2 in its local xy plane facing +z, so each quad's
       to_world has the columns edge1 / 2, edge2 / 2, the unit normal and the centre
       corner + (edge1 + edge2) / 2.
     - The area light is geometry that emits on its front only and absorbs on both sides
       (apm-engine's emitter material): a black diffuse BSDF.
     - The mirror reflects 0.95 of the light, the glass is a smooth dielectric of ior 1.5
       in air with no tint, the walls are Lambertian.
     - Pinhole camera, 70 degree vertical field of view, box pixel filter (the engine's
       sub-samples are uniform in the pixel). No bounce cap: the reference is unbiased. -->
<scene version="3.0.0">
    <default name="spp" value="256"/>
    <default name="width" value="300"/>
    <default name="height" value="450"/>

    <integrator type="path">
        <integer name="max_depth" value="-1"/>
        <integer name="rr_depth" value="5"/>
        <boolean name="hide_emitters" value="false"/>
    </integrator>

    <sensor type="perspective">
        <string name="fov_axis" value="y"/>
        <float name="fov" value="70"/>
        <float name="near_clip" value="0.001"/>
        <transform name="to_world">
            <lookat origin="0, 1.5, 1.45" target="0, 1.2, -1.5" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$width"/>
            <integer name="height" value="$height"/>
            <string name="pixel_format" value="rgb"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.75, 0.75, 0.75"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.75, 0.15, 0.15"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.15, 0.75, 0.15"/>
    </bsdf>
    <bsdf type="conductor" id="mirror">
        <string name="material" value="none"/>
        <rgb name="specular_reflectance" value="0.95, 0.95, 0.95"/>
    </bsdf>
    <bsdf type="dielectric" id="glass">
        <float name="int_ior" value="1.5"/>
        <float name="ext_ior" value="1.0"/>
    </bsdf>
    <bsdf type="diffuse" id="absorber">
        <rgb name="reflectance" value="0, 0, 0"/>
    </bsdf>

    <!-- floor: corner (-1, 0, -1.5), edge1 (0, 0, 3), edge2 (2, 0, 0), normal +y -->
    <shape type="rectangle" id="floor">
        <transform name="to_world">
            <matrix value="0 1 0 0   0 0 1 0   1.5 0 0 0   0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- ceiling: corner (-1, 3, -1.5), edge1 (2, 0, 0), edge2 (0, 0, 3), normal -y -->
    <shape type="rectangle" id="ceiling">
        <transform name="to_world">
            <matrix value="1 0 0 0   0 0 -1 3   0 1.5 0 0   0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- back wall: corner (-1, 0, -1.5), edge1 (2, 0, 0), edge2 (0, 3, 0), normal +z -->
    <shape type="rectangle" id="back_wall">
        <transform name="to_world">
            <matrix value="1 0 0 0   0 1.5 0 1.5   0 0 1 -1.5   0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- front wall: corner (-1, 0, 1.5), edge1 (0, 3, 0), edge2 (2, 0, 0), normal -z -->
    <shape type="rectangle" id="front_wall">
        <transform name="to_world">
            <matrix value="0 1 0 0   1.5 0 0 1.5   0 0 -1 1.5   0 0 0 1"/>
        </transform>
        <ref id="white"/>
    </shape>
    <!-- left wall: corner (-1, 0, -1.5), edge1 (0, 3, 0), edge2 (0, 0, 3), normal +x -->
    <shape type="rectangle" id="left_wall">
        <transform name="to_world">
            <matrix value="0 0 1 -1   1.5 0 0 1.5   0 1.5 0 0   0 0 0 1"/>
        </transform>
        <ref id="red"/>
    </shape>
    <!-- right wall: corner (1, 0, -1.5), edge1 (0, 0, 3), edge2 (0, 3, 0), normal -x -->
    <shape type="rectangle" id="right_wall">
        <transform name="to_world">
            <matrix value="0 0 -1 1   0 1.5 0 1.5   1.5 0 0 0   0 0 0 1"/>
        </transform>
        <ref id="green"/>
    </shape>

    <shape type="sphere" id="diffuse_sphere">
        <point name="center" x="-0.5" y="0.38" z="-0.95"/>
        <float name="radius" value="0.38"/>
        <ref id="white"/>
    </shape>
    <shape type="sphere" id="mirror_sphere">
        <point name="center" x="0.45" y="0.38" z="-1.0"/>
        <float name="radius" value="0.38"/>
        <ref id="mirror"/>
    </shape>
    <shape type="sphere" id="glass_sphere">
        <point name="center" x="0.2" y="0.38" z="-0.45"/>
        <float name="radius" value="0.38"/>
        <ref id="glass"/>
    </shape>

    <!-- light: centre (0, 2.999, -0.5), edge1 (0.6, 0, 0), edge2 (0, 0, 0.6), emitting
         along cross(edge1, edge2) = -y with radiance 40 -->
    <shape type="rectangle" id="light">
        <transform name="to_world">
            <matrix value="0.3 0 0 0   0 0 -1 2.999   0 0.3 0 -0.5   0 0 0 1"/>
        </transform>
        <ref id="absorber"/>
        <emitter type="area">
            <rgb name="radiance" value="40, 40, 40"/>
        </emitter>
    </shape>
</scene>

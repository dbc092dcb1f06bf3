<scene version="3.0.0">
    <sensor type="perspective"><float name="fov" value="40"/></sensor>
    <texture type="bitmap" id="t"><string name="filename" value="x.png"/></texture>
    <emitter type="envmap"/>
    <shape type="sphere"><transform name="to_world"><scale x="2"/></transform></shape>
</scene>

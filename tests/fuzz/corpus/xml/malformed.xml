<?xml version="1.0"?>
<scene version="3.0.0"><sensor type="perspective"><float name="fov" value="$undefined"/>
<shape type="rectangle"><emitter type="area"><rgb name="radiance" value="1, 2"/></emitter>

// Mitsuba 3 XML scenes (docs/SCENE_FORMAT.md, "Mitsuba 3 XML scenes") -> the equivalent
// YAML scene file, which the one YAML loader then checks and reads: an XML scene becomes
// exactly the apm::Scene its converted YAML (`apm-engine convert`) would.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "engine/scene/scene.h"

namespace apm {

struct MitsubaYaml {
    std::string yaml;                   // a scene file of docs/SCENE_FORMAT.md
    std::vector<int> xml_lines;         // per line of yaml (0-based): its XML line, or 0
    std::vector<std::string> warnings;  // "ORIGIN:LINE: ..." for what is ignored
};

// How a mesh file name of the XML is written into the YAML (default: unchanged).
using MeshPathMap = std::function<std::string(const std::string&)>;

// Throws SceneError "ORIGIN:LINE: message" for XML that is malformed, or content the
// engine cannot render (naming the element); never anything else for bad input.
MitsubaYaml mitsuba_to_yaml(const std::string& xml, const std::string& origin,
                            const MeshPathMap& mesh_path = {});

// A Mitsuba 3 XML scene from text, as load_scene reads a file whose name ends in .xml:
// messages name the XML's lines; what only steers Mitsuba (integrator, sampler, rfilter)
// is a logged warning. Meshes relative to the working folder.
Scene load_mitsuba_scene_from_string(const std::string& xml, const std::string& origin,
                                     const std::vector<Override>& overrides = {});

// Whether load_scene reads `path` as Mitsuba XML: its name ends in ".xml" (any case).
bool is_mitsuba_xml_path(const std::string& path);

// `apm-engine convert`: the YAML text of the XML scene at xml_path, checked by loading
// it, with relative mesh paths rewritten to be relative to yaml_path's folder.
std::string convert_mitsuba_file(const std::string& xml_path,
                                 const std::string& yaml_path);

}  // namespace apm

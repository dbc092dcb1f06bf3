// Mesh files through Assimp. The engine picks the format itself (so that a PLY named .obj
// is never read as OBJ text) and hands Assimp a name of that format's extension; every
// file Assimp opens comes through MeshFiles, which serves the bytes already read and
// reads the files they refer to with the engine's input limits. Assimp logs to its
// DefaultLogger, a NullLogger unless someone creates one: it prints nothing.

#include "engine/scene/mesh_import.h"

#include <assimp/MemoryIOWrapper.h>
#include <assimp/importerdesc.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <algorithm>
#include <assimp/IOSystem.hpp>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <string_view>

#include "engine/scene/glb_check.h"
#include "engine/scene/input_file.h"
#include "engine/scene/obj_check.h"
#include "engine/scene/ply_check.h"
#include "engine/scene/text.h"

namespace apm {
namespace {

namespace fs = std::filesystem;

enum class Format { Obj, Ply, Gltf, Stl };

struct FormatInfo {
    Format format;
    const char* name;       // MeshFile::format
    const char* extension;  // the one Assimp is given
    const char* importer;   // aiImporterDesc::mName of the Assimp importer that reads it
};

constexpr FormatInfo kFormats[] = {
    {Format::Obj, "OBJ", ".obj", "Wavefront Object Importer"},
    {Format::Ply, "PLY", ".ply", "Stanford Polygon Library (PLY) Importer"},
    {Format::Gltf, "glTF", ".gltf", "glTF2 Importer"},
    {Format::Stl, "STL", ".stl", "Stereolithography (STL) Importer"},
};

const FormatInfo& info(Format f) {
    return *std::find_if(std::begin(kFormats), std::end(kFormats),
                         [&](const FormatInfo& i) { return i.format == f; });
}

// The file's format: a magic number first, then the extension (.glb reads as .gltf:
// Assimp's glTF 2 importer tells the two apart by content).
Format format_of(std::string_view bytes, const fs::path& path, const std::string& origin,
                 std::string& extension) {
    auto starts = [&](std::string_view magic) {
        return bytes.substr(0, magic.size()) == magic;
    };
    if (starts("ply\n") || starts("ply\r")) return extension = ".ply", Format::Ply;
    if (starts("glTF")) return extension = ".glb", Format::Gltf;
    std::string ext = path.extension().string();
    for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
    extension = ext;
    if (ext == ".glb") return Format::Gltf;
    for (const FormatInfo& i : kFormats)
        if (ext == i.extension) return i.format;
    throw SceneError(fmt::format(
        "{}: unknown mesh format '{}' (expected .obj, .ply, .gltf, .glb or .stl)", origin,
        echo(ext)));
}

// Every file Assimp opens: the mesh file from memory, the rest read from disk once each.
class MeshFiles : public Assimp::IOSystem {
  public:
    MeshFiles(std::string main, const std::string& bytes) : main_(std::move(main)) {
        files_[main_] = {bytes, {}};
    }
    bool Exists(const char* name) const override {
        return const_cast<MeshFiles*>(this)->read(name).problem.empty();
    }
    char getOsSeparator() const override { return '/'; }
    Assimp::IOStream* Open(const char* name, const char* mode) override {
        if (std::string_view(mode).find_first_of("wa+") != std::string_view::npos)
            return nullptr;  // reading only
        const FileRead& f = read(name);
        if (!f.problem.empty()) {
            failed_.push_back(fmt::format("'{}' {}", echo(name), f.problem));
            return nullptr;
        }
        opened_.insert(name);
        return new Assimp::MemoryIOStream(reinterpret_cast<const uint8_t*>(f.text.data()),
                                          f.text.size());
    }
    void Close(Assimp::IOStream* s) override { delete s; }

    // The files other than the mesh file that Assimp opened, and those it could not.
    std::vector<const std::string*> referenced_texts() const {
        std::vector<const std::string*> out;
        for (const std::string& n : opened_)
            if (n != main_) out.push_back(&files_.at(n).text);
        return out;
    }
    const std::vector<std::string>& failed() const { return failed_; }

  private:
    const FileRead& read(const std::string& name) {
        auto it = files_.find(name);
        if (it == files_.end()) it = files_.emplace(name, read_input_file(name)).first;
        return it->second;
    }
    std::string main_;
    std::map<std::string, FileRead> files_;
    std::set<std::string> opened_;
    std::vector<std::string> failed_;
};

// The material names an MTL text defines (its `newmtl` lines, as Assimp reads them).
std::set<std::string> mtl_names(std::string_view text) {
    std::set<std::string> out;
    size_t pos = 0;
    while (pos < text.size()) {
        size_t end = std::min(text.find_first_of("\r\n", pos), text.size());
        std::string_view l = text.substr(pos, end - pos);
        pos = end + 1;
        const size_t start = l.find_first_not_of(" \t");
        if (start == std::string_view::npos) continue;
        l.remove_prefix(start);
        if (l.substr(0, 7) != "newmtl " && l.substr(0, 7) != "newmtl\t") continue;
        l.remove_prefix(7);
        const size_t a = l.find_first_not_of(" \t"), b = l.find_last_not_of(" \t");
        if (a != std::string_view::npos) out.emplace(l.substr(a, b - a + 1));
    }
    return out;
}

Vec3 to_vec3(const aiVector3D& v) { return {v.x, v.y, v.z}; }

struct Walk {
    const aiScene& scene;
    Format format;
    std::map<unsigned, size_t> part_of_material;  // aiScene material -> MeshFile part
    MeshFile out;

    MeshPart& part(unsigned material) {
        auto it = part_of_material.find(material);
        if (it != part_of_material.end()) return out.parts[it->second];
        part_of_material[material] = out.parts.size();
        MeshPart p;
        const bool gltf = format == Format::Gltf;
        // Assimp's glTF 2 importer appends an unnamed default material for primitives
        // without one.
        const bool gltf_default = gltf && material + 1 == scene.mNumMaterials;
        if (material < scene.mNumMaterials && !gltf_default) {
            const aiMaterial& m = *scene.mMaterials[material];
            aiString name;
            if (m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) p.material = name.C_Str();
            if (p.material.empty()) p.material = fmt::format("material{}", material);
            aiColor3D c;
            if (p.material != AI_DEFAULT_MATERIAL_NAME &&
                (gltf ? m.Get(AI_MATKEY_BASE_COLOR, c)
                      : m.Get(AI_MATKEY_COLOR_DIFFUSE, c)) == AI_SUCCESS)
                p.diffuse = Vec3{c.r, c.g, c.b};
        }
        out.parts.push_back(std::move(p));
        return out.parts.back();
    }

    void node(const aiNode& n, const aiMatrix4x4& parent, int depth) {
        if (depth > 1000) return;  // glTF nodes could nest without end
        const aiMatrix4x4 m = parent * n.mTransformation;
        const bool identity = m.IsIdentity();
        for (unsigned i = 0; i < n.mNumMeshes; ++i) {
            if (n.mMeshes[i] >= scene.mNumMeshes) continue;
            const aiMesh& mesh = *scene.mMeshes[n.mMeshes[i]];
            std::vector<Triangle>* tris = nullptr;
            for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
                const aiFace& face = mesh.mFaces[f];
                if (face.mNumIndices != 3) continue;  // lines and points
                Vec3 v[3];
                bool valid = true;
                for (int k = 0; k < 3; ++k) {
                    if (face.mIndices[k] >= mesh.mNumVertices) valid = false;
                    if (!valid) break;
                    const aiVector3D& p = mesh.mVertices[face.mIndices[k]];
                    v[k] = to_vec3(identity ? p : m * p);
                }
                if (!valid) continue;
                if (!tris) tris = &part(mesh.mMaterialIndex).triangles;
                tris->push_back({v[0], v[1], v[2], 0});
            }
        }
        for (unsigned c = 0; c < n.mNumChildren; ++c)
            if (n.mChildren[c]) node(*n.mChildren[c], m, depth + 1);
    }
};

}  // namespace

MeshFile import_mesh(const std::string& bytes, const fs::path& path,
                     const std::string& origin, bool materials) {
    std::string extension;
    const Format format = format_of(bytes, path, origin, extension);
    std::vector<ObjVertex> obj_vertices;
    if (format == Format::Obj) obj_vertices = check_obj_text(bytes, origin);
    if (format == Format::Ply) check_ply_header(bytes, origin);
    if (bytes.compare(0, 4, "glTF") == 0) check_glb_container(bytes, origin);
    fs::path name = path;
    if (path.extension() != extension) name.replace_extension(extension);

    Assimp::Importer importer;
    auto* files = new MeshFiles(name.string(), bytes);
    importer.SetIOHandler(files);  // owned by the importer
    const aiScene* scene = importer.ReadFile(name.string(), 0);
    // Triangulate splits polygons; no step that moves, merges or drops vertices. The
    // validation runs first and refuses what an importer left inconsistent (indices past
    // the vertices of a truncated file), on which Triangulate would crash. A file without
    // faces is told apart before it: the validation's message would be "Mesh contains no
    // faces".
    bool faces = false;
    for (unsigned i = 0; scene && i < scene->mNumMeshes; ++i)
        faces = faces || (scene->mMeshes[i] && scene->mMeshes[i]->mNumFaces > 0);
    if (scene && !faces) return {info(format).name, {}, {}};
    if (scene)
        scene = importer.ApplyPostProcessing(aiProcess_ValidateDataStructure |
                                             aiProcess_Triangulate);
    auto referenced = [&] {
        return files->failed().empty()
                   ? std::string()
                   : fmt::format(" (cannot read {})", files->failed().front());
    };
    if (!scene) {
        std::string why = importer.GetErrorString();
        while (!why.empty() && std::isspace(static_cast<unsigned char>(why.back())))
            why.pop_back();
        throw SceneError(fmt::format("{}: {}{}", origin, echo(why), referenced()));
    }
    const aiImporterDesc* desc = importer.GetImporterInfo(
        size_t(importer.GetPropertyInteger("importerIndex", -1)));
    if (!desc || std::string_view(desc->mName) != info(format).importer)
        throw SceneError(fmt::format("{}: not a {} file Assimp can read{}", origin,
                                     info(format).name, referenced()));

    Walk walk{*scene, format, {}, {info(format).name, {}, {}}};
    if (scene->mRootNode) walk.node(*scene->mRootNode, aiMatrix4x4(), 0);
    if (materials && format == Format::Obj) {
        // Assimp goes on without a missing MTL, and invents a grey material for a
        // usemtl the MTL does not define: neither is what the file means.
        if (!files->failed().empty())
            throw SceneError(fmt::format("{}: cannot read its material library {}",
                                         origin, files->failed().front()));
        std::set<std::string> defined;
        for (const std::string* t : files->referenced_texts())
            defined.merge(mtl_names(*t));
        for (const MeshPart& p : walk.out.parts)
            if (p.diffuse && !defined.count(p.material))
                throw SceneError(fmt::format(
                    "{}: usemtl '{}' names no material of its material libraries", origin,
                    echo(p.material)));
    }
    walk.out.obj_vertices = std::move(obj_vertices);
    return std::move(walk.out);
}

size_t MeshFile::line_of(Vec3 local) const {
    // Assimp's fast_atof may round a coordinate differently from the check's strtod.
    size_t line = 0;
    float best = std::numeric_limits<float>::infinity();
    for (const ObjVertex& v : obj_vertices) {
        const Vec3 d = v.position - local;
        const float dist = std::fabs(d.x) + std::fabs(d.y) + std::fabs(d.z);
        if (dist < best) best = dist, line = v.line;
    }
    return line;
}

}  // namespace apm

// comicpass: renderer presets. Each maps the semantic roles to the AOV names
// a renderer writes, and records the coordinate space of its position and
// normal AOVs (distances are the same in world and camera space, but
// lighting directions are not).
#include "gbuffer/renderer_presets.h"

#include <fmt/format.h>

#include "util/text.h"

namespace comicpass {

const char* space_name(Space space)
{
    return space == Space::World ? "world" : "camera";
}

const RoleSource* RendererPreset::source(Role role) const
{
    for (const RoleSource& s : roles)
        if (s.role == role)
            return &s;
    return nullptr;
}

namespace {

using C = AovCandidate;
const Space World = Space::World;
const Space Camera = Space::Camera;

// Blender, Cycles/EEVEE multilayer EXR. Layers are "<ViewLayer>.<Pass>";
// the view-layer prefix is matched by suffix. Pass names: Blender manual,
// "Render Layers > Passes" (3.x short names) and the 4.x long names from
// the 4.0 release notes. Position and Normal are in world space.
RendererPreset blender_preset()
{
    const std::string data = "enable View Layer Properties > Passes > Data > ";
    const std::string light =
        "enable View Layer Properties > Passes > Light > ";
    return {"blender",
            "Blender 3.x and 4.x (Cycles, EEVEE) multilayer EXR",
            {
                {Role::Position, {C{"Position", {}, World}}, data + "Position"},
                {Role::Normal, {C{"Normal", {}, World}}, data + "Normal"},
                {Role::Uv, {C{"UV", {"U", "V"}}}, data + "UV"},
                {Role::Depth, {C{"Depth", {}}, C{"Z", {}}}, data + "Z"},
                {Role::Albedo,
                 {C{"DiffCol", {}}, C{"Diffuse Color", {}}},
                 light + "Diffuse > Color"},
                {Role::DiffuseLight,
                 {C{"DiffDir", {}}, C{"Diffuse Direct", {}}},
                 light + "Diffuse > Direct"},
                {Role::SpecularLight,
                 {C{"GlossDir", {}}, C{"Glossy Direct", {}}},
                 light + "Glossy > Direct"},
                {Role::SpecularColor,
                 {C{"GlossCol", {}}, C{"Glossy Color", {}}},
                 light + "Glossy > Color"},
                {Role::ObjectId,
                 {C{"IndexOB", {}}, C{"Object Index", {}}},
                 data + "Indexes > Object Index"},
                {Role::MaterialId,
                 {C{"IndexMA", {}}, C{"Material Index", {}}},
                 data + "Indexes > Material Index"},
                {Role::Beauty,
                 {C{"Combined", {"R", "G", "B"}}, C{"Image", {"R", "G", "B"}}},
                 data + "Combined"},
                {Role::Alpha,
                 {C{"Combined", {"A"}}, C{"Image", {"A"}}},
                 data + "Combined, and Film > Transparent"},
            },
            {"BlenderMultiChannel", "cycles/"},
            {"Blender"}};
}

// Arnold (driver_exr). AOV names: Arnold User Guide, "AOVs" (RGBA, P, N, Z,
// albedo, diffuse_direct, specular_direct, specular_albedo, ID). P and N are
// world space.
RendererPreset arnold_preset()
{
    const std::string hint = "add the Arnold AOV ";
    return {"arnold",
            "Arnold (MtoA, HtoA, KtoA, C4DtoA) driver_exr AOVs",
            {
                {Role::Position, {C{"P", {}, World}}, hint + "P"},
                {Role::Normal, {C{"N", {}, World}}, hint + "N"},
                {Role::Uv,
                 {C{"uv", {}}, C{"UV", {}}, C{"st", {}}},
                 "add a user AOV 'uv' (aiUtility, shade mode flat, color "
                 "mode uv)"},
                {Role::Depth, {C{"Z", {}}, C{"", {"Z"}}}, hint + "Z"},
                {Role::Albedo,
                 {C{"diffuse_albedo", {}}, C{"albedo", {}}},
                 hint + "diffuse_albedo"},
                {Role::DiffuseLight,
                 {C{"diffuse_direct", {}}},
                 hint + "diffuse_direct"},
                {Role::SpecularLight,
                 {C{"specular_direct", {}}},
                 hint + "specular_direct"},
                {Role::SpecularColor,
                 {C{"specular_albedo", {}}},
                 hint + "specular_albedo"},
                {Role::ObjectId, {C{"ID", {}}}, hint + "ID"},
                {Role::MaterialId,
                 {C{"shader_id", {}}},
                 "add a user AOV 'shader_id'"},
                {Role::Beauty,
                 {C{"RGBA", {"R", "G", "B"}}, C{"", {"R", "G", "B"}}},
                 hint + "RGBA"},
                {Role::Alpha, {C{"RGBA", {"A"}}, C{"", {"A"}}}, hint + "RGBA"},
            },
            {"arnold/"},
            {"Arnold", "MtoA", "HtoA", "KtoA", "C4DtoA"}};
}

// Karma (Houdini Solaris). AOV names: Houdini docs, "Karma render
// properties > Image Output > AOVs" (C, P, N, depth, albedo, directdiffuse,
// directglossyreflection, objid). Karma's P and N are camera space, like
// Mantra's.
RendererPreset karma_preset()
{
    const std::string hint = "add the Karma AOV ";
    return {
        "karma",
        "Karma XPU/CPU (Houdini Solaris) AOVs",
        {
            {Role::Position, {C{"P", {}, Camera}}, hint + "P"},
            {Role::Normal, {C{"N", {}, Camera}}, hint + "N"},
            {Role::Uv, {C{"uv", {}}, C{"st", {}}}, "add a primvar AOV 'uv'"},
            {Role::Depth, {C{"depth", {}}, C{"Pz", {}}}, hint + "depth"},
            {Role::Albedo, {C{"albedo", {}}}, hint + "albedo"},
            {Role::DiffuseLight,
             {C{"directdiffuse", {}}},
             hint + "directdiffuse"},
            {Role::SpecularLight,
             {C{"directglossyreflection", {}}, C{"directreflection", {}}},
             hint + "directglossyreflection"},
            {Role::SpecularColor,
             {C{"glossyreflectioncolor", {}}},
             hint + "glossyreflectioncolor"},
            {Role::ObjectId, {C{"objid", {}}, C{"primid", {}}}, hint + "objid"},
            {Role::MaterialId, {C{"materialid", {}}}, hint + "materialid"},
            {Role::Beauty,
             {C{"C", {"R", "G", "B"}}, C{"", {"R", "G", "B"}}},
             hint + "C"},
            {Role::Alpha, {C{"C", {"A"}}, C{"", {"A"}}}, hint + "C"},
        },
        // husk writes its statistics as renderTime(_s) and
        // renderMemory(_s); Karma's own attributes start karma:.
        {"renderTime_s", "renderMemory_s", "karma:", "husk/"},
        {"Karma", "husk"}};
}

// RenderMan (PxrDisplay / d_openexr). AOV names: RenderMan docs, "Denoiser
// AOVs" (albedo, directDiffuse, directSpecular) and "Built-in display
// channels" (Ci, a, P, Nn, z, __Pworld, __Nworld, __st). The world-space
// __Pworld and __Nworld are preferred; P and Nn are camera space.
RendererPreset renderman_preset()
{
    const std::string hint = "add the RenderMan display channel ";
    return {
        "renderman",
        "RenderMan 24+ (PxrDisplay, d_openexr)",
        {
            {Role::Position,
             {C{"__Pworld", {}, World}, C{"P", {}, Camera}},
             hint + "__Pworld"},
            {Role::Normal,
             {C{"__Nworld", {}, World}, C{"Nn", {}, Camera}},
             hint + "__Nworld"},
            {Role::Uv, {C{"__st", {}}, C{"st", {}}}, hint + "__st"},
            {Role::Depth, {C{"z", {}}, C{"__depth", {}}}, hint + "z"},
            {Role::Albedo, {C{"albedo", {}}}, hint + "albedo"},
            {Role::DiffuseLight,
             {C{"directDiffuse", {}}},
             hint + "directDiffuse"},
            {Role::SpecularLight,
             {C{"directSpecular", {}}},
             hint + "directSpecular"},
            {Role::SpecularColor,
             {C{"specularColor", {}}},
             hint + "specularColor"},
            {Role::ObjectId, {C{"__id", {}}, C{"id", {}}}, hint + "__id"},
            {Role::MaterialId, {C{"__materialid", {}}}, hint + "__materialid"},
            {Role::Beauty, {C{"Ci", {}}, C{"", {"R", "G", "B"}}}, hint + "Ci"},
            {Role::Alpha, {C{"a", {}}, C{"", {"A"}}}, hint + "a"},
        },
        {"rman/", "PixarRenderMan"},
        {"RenderMan", "PRMan"}};
}

// V-Ray render elements. Names: V-Ray docs, "Render Elements" (VRayDiffuse
// Filter, VRayLighting, VRaySpecular, VRayReflectionFilter, VRayNormals,
// VRayZDepth, VRayObjectID, VRayMtlID, VRayWorldPosition via Sampler Info)
// as V-Ray for 3ds Max names them, then V-Ray for Maya's default element
// names (diffuse is the diffuse filter, an albedo; lighting, specular,
// normals, zDepth or Z, reflectionFilter, objectID, materialID).
// Normals are camera space; the Sampler Info point is world space.
RendererPreset vray_preset()
{
    const std::string hint = "add the V-Ray render element ";
    return {"vray",
            "V-Ray 5+ render elements",
            {
                {Role::Position,
                 {C{"VRayWorldPosition", {}, World},
                  C{"VRaySamplerInfo", {}, World}, C{"samplerInfo", {}, World}},
                 hint + "Sampler Info (point, world space)"},
                {Role::Normal,
                 {C{"VRayNormals", {}, Camera}, C{"normals", {}, Camera}},
                 hint + "VRayNormals (Maya: Normals)"},
                {Role::Uv,
                 {C{"VRayUVW", {}}, C{"uv", {}}},
                 hint + "Sampler Info (UVW)"},
                {Role::Depth,
                 {C{"VRayZDepth", {}}, C{"zDepth", {}}, C{"Z", {}}},
                 hint + "VRayZDepth (with clamp off)"},
                {Role::Albedo,
                 {C{"VRayDiffuseFilter", {}}, C{"diffuse", {}}},
                 hint + "VRayDiffuseFilter (Maya: Diffuse)"},
                {Role::DiffuseLight,
                 {C{"VRayLighting", {}}, C{"lighting", {}}},
                 hint + "VRayLighting (Maya: Lighting)"},
                {Role::SpecularLight,
                 {C{"VRaySpecular", {}}, C{"VRayReflection", {}},
                  C{"specular", {}}},
                 hint + "VRaySpecular (Maya: Specular)"},
                {Role::SpecularColor,
                 {C{"VRayReflectionFilter", {}}, C{"reflectionFilter", {}}},
                 hint + "VRayReflectionFilter"},
                {Role::ObjectId,
                 {C{"VRayObjectID", {}}, C{"objectID", {}}, C{"renderID", {}}},
                 hint + "VRayObjectID"},
                {Role::MaterialId,
                 {C{"VRayMtlID", {}}, C{"materialID", {}}},
                 hint + "VRayMtlID"},
                {Role::Beauty,
                 {C{"", {"R", "G", "B"}}},
                 "enable the RGB color output"},
                {Role::Alpha, {C{"", {"A"}}}, "enable the Alpha output"},
            },
            {"vrayInfo/", "vray/"},
            {"V-Ray", "VRay"}};
}

// Unreal Engine Movie Render Queue, "Deferred Rendering" with the
// visualisation buffers (BaseColor, WorldNormal, SceneDepth, WorldPosition).
// Normals and positions are world space (centimetres).
RendererPreset unreal_preset()
{
    const std::string hint = "add the Movie Render Queue buffer ";
    return {
        "unreal",
        "Unreal Engine 5 Movie Render Queue deferred buffers",
        {
            {Role::Position,
             {C{"WorldPosition", {}, World}},
             hint + "WorldPosition"},
            {Role::Normal, {C{"WorldNormal", {}, World}}, hint + "WorldNormal"},
            {Role::Uv,
             {C{"UV", {}}, C{"TexCoord", {}}},
             "add a custom material buffer 'UV'"},
            {Role::Depth, {C{"SceneDepth", {}}}, hint + "SceneDepth"},
            {Role::Albedo,
             {C{"BaseColor", {}}, C{"DiffuseColor", {}}},
             hint + "BaseColor"},
            {Role::DiffuseLight,
             {C{"DiffuseLighting", {}}},
             "add a custom buffer 'DiffuseLighting'"},
            {Role::SpecularLight,
             {C{"SpecularLighting", {}}},
             "add a custom buffer 'SpecularLighting'"},
            {Role::SpecularColor,
             {C{"SpecularColor", {}}},
             hint + "SpecularColor"},
            {Role::ObjectId,
             {C{"ObjectId", {}}, C{"ActorHitProxyMask", {}}},
             "enable the Object Ids (Limited) render pass"},
            {Role::MaterialId,
             {C{"MaterialId", {}}},
             "add a custom buffer 'MaterialId'"},
            {Role::Beauty,
             {C{"FinalImage", {"R", "G", "B"}}, C{"", {"R", "G", "B"}}},
             "enable the FinalImage pass"},
            {Role::Alpha,
             {C{"FinalImage", {"A"}}, C{"", {"A"}}},
             "enable Accumulate Alpha"},
        },
        {"unreal/"},
        {"Unreal"},
        /*integer_ids=*/false};
}

// The lowest common denominator: the short AOV names most pipelines use.
RendererPreset generic_preset()
{
    const std::string hint = "write an AOV named ";
    return {
        "generic",
        "generic short names (P, N, Z, uv, albedo ...), world space",
        {
            {Role::Position,
             {C{"P", {}, World}, C{"position", {}, World},
              C{"Pworld", {}, World}},
             hint + "P"},
            {Role::Normal,
             {C{"N", {}, World}, C{"normal", {}, World}},
             hint + "N"},
            {Role::Uv, {C{"uv", {}}, C{"UV", {}}, C{"st", {}}}, hint + "uv"},
            {Role::Depth,
             {C{"Z", {}}, C{"depth", {}}, C{"", {"Z"}}},
             hint + "Z"},
            {Role::Albedo,
             {C{"albedo", {}}, C{"diffuse_albedo", {}}, C{"basecolor", {}}},
             hint + "albedo"},
            // Not "diffuse": it is light in Arnold but the albedo filter in
            // V-Ray, and an albedo read as light would shade everything.
            {Role::DiffuseLight,
             {C{"diffuse_direct", {}}},
             hint + "diffuse_direct"},
            {Role::SpecularLight,
             {C{"specular_direct", {}}, C{"specular", {}}},
             hint + "specular_direct"},
            {Role::SpecularColor,
             {C{"specular_albedo", {}}, C{"specular_color", {}}},
             hint + "specular_albedo"},
            {Role::ObjectId,
             {C{"id", {}}, C{"object_id", {}}, C{"objectId", {}}},
             hint + "object_id"},
            {Role::MaterialId,
             {C{"material_id", {}}, C{"materialId", {}}},
             hint + "material_id"},
            {Role::Beauty,
             {C{"", {"R", "G", "B"}}, C{"rgba", {"R", "G", "B"}},
              C{"beauty", {"R", "G", "B"}}},
             "write the beauty as R, G, B"},
            {Role::Alpha,
             {C{"", {"A"}}, C{"rgba", {"A"}}, C{"beauty", {"A"}}},
             "write the beauty alpha as A"},
        },
        {},
        {}};
}

} // namespace

const std::vector<RendererPreset>& renderer_presets()
{
    static const std::vector<RendererPreset> presets = {
        blender_preset(), arnold_preset(), karma_preset(),  renderman_preset(),
        vray_preset(),    unreal_preset(), generic_preset()};
    return presets;
}

const RendererPreset* find_renderer_preset(const std::string& name)
{
    for (const RendererPreset& p : renderer_presets())
        if (text::iequals(p.name, name))
            return &p;
    return nullptr;
}

} // namespace comicpass

// The sections of a scene document that parse_scene reads in order (sim/io/scene.cpp): the node
// tree, the bodies, the probe and the pairs (sim/io/scene_bodies.cpp). Internal to the reader.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "sim/io/scene.hpp"

namespace sim {

// The nodes of parent_obj[key] (and their children), each with its world transform.
void read_nodes(JsonObject& parent_obj, const std::string& key, int parent, std::vector<SceneNode>& nodes,
                std::map<std::string, int>& by_name);
// /bodies into s.bodies (world space, fixed flags and attachments resolved), s.body_node and the
// looks in s.render.bodies; returns each body's index by name.
std::map<std::string, int> read_bodies(JsonObject& root, const std::map<std::string, int>& node_by_name,
                                       const std::string& base_dir, Scene& s);
Probe read_probe(JsonObject& o, const std::string& base_dir);
// /simulation/pairs by name into s.pairs (the probe second) and the normalized document.
void read_pairs(JsonObject& sim, const std::map<std::string, int>& body_by_name, Scene& s);

}  // namespace sim

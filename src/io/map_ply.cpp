// The map as a binary little-endian PLY in the layout of 3D Gaussian splatting (docs/formats.md).
#include <hierslam/error.h>
#include <hierslam/map_io.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

namespace hierslam {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "map_ply.cpp writes floats as they lie in memory, which is little-endian here");

// The zeroth spherical-harmonic basis value: 3DGS stores colour as f_dc = (rgb - 0.5) / C0.
constexpr float kSh0 = 0.28209479f;

// The properties save_map_ply writes before the semantic ones, in order.
const char* const kBaseProperties[] = {"x", "y", "z", "f_dc_0", "f_dc_1", "f_dc_2", "opacity",
                                       "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2",
                                       "rot_3"};
constexpr int kBaseCount = sizeof(kBaseProperties) / sizeof(kBaseProperties[0]);

}  // namespace

void save_map_ply(const std::string& path, const GaussianMap& map, const std::string& comment) {
  if (comment.find_first_of("\r\n") != std::string::npos)
    throw Error(path + ": a PLY header comment must be one line");
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(path + ": cannot write map");
  const int D = map.semantic_dims();
  const size_t n = map.size();

  out << "ply\nformat binary_little_endian 1.0\ncomment hierslam map\n";
  if (!comment.empty()) out << "comment " << comment << "\n";
  out << "element vertex " << n << "\n";
  for (const char* name : kBaseProperties) out << "property float " << name << "\n";
  for (int d = 0; d < D; ++d) out << "property float sem_" << d << "\n";
  out << "end_header\n";

  std::vector<float> record(static_cast<size_t>(kBaseCount + D));
  for (size_t i = 0; i < n; ++i) {
    float* r = record.data();
    for (int k = 0; k < 3; ++k) r[k] = map.means()[3 * i + k];
    for (int k = 0; k < 3; ++k) r[3 + k] = (map.colors()[3 * i + k] - 0.5f) / kSh0;
    r[6] = map.opacity_logits()[i];
    for (int k = 0; k < 3; ++k) r[7 + k] = map.log_radii()[i];  // isotropic: one radius, thrice
    r[10] = 1, r[11] = 0, r[12] = 0, r[13] = 0;                  // identity rotation (w x y z)
    for (int d = 0; d < D; ++d) r[kBaseCount + d] = map.semantics()[i * D + d];
    out.write(reinterpret_cast<const char*>(record.data()),
              static_cast<std::streamsize>(record.size() * sizeof(float)));
  }
  out.close();
  if (!out) throw Error(path + ": write failed");
}

void save_map_ply_atomically(const std::string& path, const GaussianMap& map, const std::string& comment) {
  const std::string temporary = path + ".tmp";
  save_map_ply(temporary, map, comment);
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);  // atomic within one folder (POSIX rename)
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(temporary, ec);
    throw Error(path + ": cannot replace the map (" + why + ")");
  }
}

namespace {

// The header of a PLY map: "ply", the format, one vertex element of float properties.
struct PlyHeader {
  size_t vertices = 0;
  std::map<std::string, int> column;  // property name -> index within a vertex record
  int columns = 0;
};

PlyHeader read_ply_header(std::istream& in, const std::string& path) {
  PlyHeader h;
  std::string line;
  if (!std::getline(in, line) || line != "ply") throw Error(path + ": not a PLY file (no \"ply\" first line)");
  bool have_vertex_element = false, have_format = false;
  for (int line_no = 2;; ++line_no) {
    if (!std::getline(in, line)) throw Error(path + ": bad PLY header (no end_header)");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    const std::string where = path + ":" + std::to_string(line_no) + ": bad PLY header: ";
    if (keyword == "end_header") break;
    if (keyword == "comment" || keyword == "obj_info" || keyword.empty()) continue;
    if (keyword == "format") {
      std::string format, version;
      words >> format >> version;
      if (format != "binary_little_endian")
        throw Error(where + "format " + format + " (only binary_little_endian is read)");
      have_format = true;
    } else if (keyword == "element") {
      std::string name;
      long long count = -1;
      words >> name >> count;
      if (name != "vertex" || have_vertex_element)
        throw Error(where + "element \"" + name + "\" (only one vertex element is read)");
      if (count < 0) throw Error(where + "vertex count missing");
      h.vertices = static_cast<size_t>(count);
      have_vertex_element = true;
    } else if (keyword == "property") {
      std::string type, name;
      words >> type >> name;
      if (!have_vertex_element) throw Error(where + "property before the vertex element");
      if (type != "float" && type != "float32")
        throw Error(where + "property " + name + " is " + type + " (only float properties are read)");
      h.column[name] = h.columns++;
    } else {
      throw Error(where + "unknown keyword \"" + keyword + "\"");
    }
  }
  if (!have_format || !have_vertex_element) throw Error(path + ": bad PLY header (no format or vertex element)");
  return h;
}

}  // namespace

GaussianMap load_map_ply(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open map (no such file?)");
  const PlyHeader header = read_ply_header(in, path);
  const std::map<std::string, int>& column = header.column;
  const size_t vertices = header.vertices;
  const int columns = header.columns;

  const auto required = [&](const std::string& name) {
    const auto it = column.find(name);
    if (it == column.end()) throw Error(path + ": bad PLY header: no property " + name);
    return it->second;
  };
  const int x = required("x"), y = required("y"), z = required("z");
  const int dc[3] = {required("f_dc_0"), required("f_dc_1"), required("f_dc_2")};
  const int opacity = required("opacity"), scale = required("scale_0");
  // D is the number of sem_ properties, which must be sem_0 .. sem_{D-1}.
  int D = 0;
  for (const auto& entry : column)
    if (entry.first.rfind("sem_", 0) == 0) ++D;
  std::vector<int> sem(static_cast<size_t>(D));
  for (int d = 0; d < D; ++d) sem[d] = required("sem_" + std::to_string(d));

  // ---- Data: `vertices` records of `columns` floats. ----
  // Compare with what the file holds before allocating, so that a damaged count cannot ask for
  // more memory than the file could fill.
  const std::streampos data_start = in.tellg();
  in.seekg(0, std::ios::end);
  const auto available = static_cast<unsigned long long>(in.tellg() - data_start);
  in.seekg(data_start);
  // Divide rather than multiply: vertices x record could wrap around 64 bits.
  const unsigned long long record = static_cast<unsigned long long>(columns) * sizeof(float);
  if (vertices > available / record)
    throw Error(path + ": truncated: the header announces " + std::to_string(vertices) + " vertices of " +
                std::to_string(record) + " bytes, the file holds " + std::to_string(available) +
                " bytes after the header");
  const unsigned long long needed = vertices * record;
  std::vector<float> data(vertices * static_cast<size_t>(columns));
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(needed));
  if (!in) throw Error(path + ": read error in the vertex data");

  GaussianMap map(D);
  map.resize(vertices);
  for (size_t i = 0; i < vertices; ++i) {
    const float* r = data.data() + i * static_cast<size_t>(columns);
    map.means()[3 * i + 0] = r[x];
    map.means()[3 * i + 1] = r[y];
    map.means()[3 * i + 2] = r[z];
    for (int k = 0; k < 3; ++k) map.colors()[3 * i + k] = r[dc[k]] * kSh0 + 0.5f;
    map.opacity_logits()[i] = r[opacity];
    map.log_radii()[i] = r[scale];
    for (int d = 0; d < D; ++d) map.semantics()[i * D + d] = r[sem[d]];
  }
  return map;
}

}  // namespace hierslam

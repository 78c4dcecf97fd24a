// Provenance of results: version, commit, command line, date, input hashes (provenance.hpp).
#include "common/provenance.hpp"

#include <array>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <stdexcept>

#ifndef TTFIT_VERSION
#define TTFIT_VERSION "unknown"
#endif

namespace ttfit {

const char* TtfitGitCommitGenerated();  // build/generated/git_commit.cpp

const char* TtfitVersion() { return TTFIT_VERSION; }
const char* TtfitGitCommit() { return TtfitGitCommitGenerated(); }

namespace {

std::string& Line() {
  static std::string line;
  return line;
}
std::vector<std::string>& Args() {
  static std::vector<std::string> args;
  return args;
}


std::string JsonEscape(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += static_cast<char>(c);
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      o += buf;
    } else {
      o += static_cast<char>(c);
    }
  }
  return o + "\"";
}

// SHA-256 compression of one 64-byte block (FIPS 180-4, section 6.2.2).
void Compress(std::array<std::uint32_t, 8>& h, const unsigned char* p) {
  static constexpr std::uint32_t k[64] = {
      0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
      0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
      0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
      0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
      0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
      0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
      0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
      0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};
  const auto rotr = [](std::uint32_t x, int n) { return (x >> n) | (x << (32 - n)); };
  std::uint32_t w[64];
  for (int i = 0; i < 16; ++i) {
    w[i] = (std::uint32_t(p[4 * i]) << 24) | (std::uint32_t(p[4 * i + 1]) << 16) | (std::uint32_t(p[4 * i + 2]) << 8) |
           std::uint32_t(p[4 * i + 3]);
  }
  for (int i = 16; i < 64; ++i) {
    const std::uint32_t s0 = rotr(w[i - 15], 7) ^ rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
    const std::uint32_t s1 = rotr(w[i - 2], 17) ^ rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
  for (int i = 0; i < 64; ++i) {
    const std::uint32_t t1 = hh + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + k[i] + w[i];
    const std::uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
    hh = g;
    g = f;
    f = e;
    e = d + t1;
    d = c;
    c = b;
    b = a;
    a = t1 + t2;
  }
  h[0] += a;
  h[1] += b;
  h[2] += c;
  h[3] += d;
  h[4] += e;
  h[5] += f;
  h[6] += g;
  h[7] += hh;
}

}  // namespace

std::string ShellQuote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=./:,@%") ==
                        std::string::npos) {
    return s;
  }
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

void SetInvocation(int argc, const char* const* argv) {
  Line().clear();
  Args().clear();
  for (int i = 0; i < argc; ++i) {
    if (i > 0) Line() += ' ';
    Line() += ShellQuote(argv[i]);
    if (i > 0) Args().emplace_back(argv[i]);
  }
}

const std::string& InvocationLine() { return Line(); }

std::vector<std::string> InvocationFiles() {
  std::vector<std::string> files;
  for (const std::string& a : Args()) {
    std::error_code ec;
    if (!a.empty() && a[0] != '-' && std::filesystem::is_regular_file(a, ec)) files.push_back(a);
  }
  return files;
}

std::string Sha256(const std::string& bytes) {
  std::array<std::uint32_t, 8> h = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                    0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t n = bytes.size();
  std::size_t i = 0;
  for (; i + 64 <= n; i += 64) Compress(h, p + i);
  unsigned char tail[128] = {};
  const std::size_t rest = n - i;
  for (std::size_t j = 0; j < rest; ++j) tail[j] = p[i + j];
  tail[rest] = 0x80;
  const std::size_t blocks = rest + 9 <= 64 ? 1 : 2;
  const std::uint64_t bits = static_cast<std::uint64_t>(n) * 8;
  for (int j = 0; j < 8; ++j) tail[blocks * 64 - 1 - j] = static_cast<unsigned char>(bits >> (8 * j));
  for (std::size_t b = 0; b < blocks; ++b) Compress(h, tail + 64 * b);
  std::string hex;
  char buf[9];
  for (std::uint32_t v : h) {
    std::snprintf(buf, sizeof buf, "%08x", v);
    hex += buf;
  }
  return hex;
}

std::string Sha256File(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot be read for its SHA-256");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error(path + ": read error while hashing");
  return Sha256(bytes);
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string ProvenanceJson(const std::vector<std::string>& inputs, const std::string& indent) {
  std::ostringstream o;
  o << "{\n"
    << indent << "  \"ttfit_version\": " << JsonEscape(TtfitVersion()) << ",\n"
    << indent << "  \"git_commit\": " << JsonEscape(TtfitGitCommit()) << ",\n"
    << indent << "  \"command_line\": " << JsonEscape(InvocationLine()) << ",\n"
    << indent << "  \"date\": " << JsonEscape(UtcNow()) << ",\n"
    << indent << "  \"inputs\": [";
  std::set<std::string> seen;
  bool first = true;
  for (const std::string& path : inputs) {
    if (path.empty()) continue;
    std::error_code ec;
    const std::filesystem::path canon = std::filesystem::weakly_canonical(path, ec);
    if (!seen.insert(ec ? path : canon.string()).second) continue;
    std::string hash;
    try {
      hash = Sha256File(path);
    } catch (const std::exception&) {
      continue;
    }
    const auto bytes = std::filesystem::file_size(path, ec);
    o << (first ? "\n" : ",\n") << indent << "    {\"path\": " << JsonEscape(path) << ", \"sha256\": \"" << hash
      << "\", \"bytes\": " << (ec ? 0 : bytes) << "}";
    first = false;
  }
  o << (first ? "]\n" : "\n" + indent + "  ]\n") << indent << "}";
  return o.str();
}

}  // namespace ttfit

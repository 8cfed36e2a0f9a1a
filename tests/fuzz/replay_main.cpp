// Runs a fuzz target's LLVMFuzzerTestOneInput over saved inputs, without libFuzzer: every
// file of the directories (or the files) given, in name order. A crash or a trapped invariant
// ends the process; the name of the input is printed before it runs.
//
//   fuzz_<name>_replay [--min-files N] DIR_OR_FILE...
//
// --min-files N: fail unless each directory holds at least N files (a corpus that went
// missing must not pass as an empty one).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

bool read_file(const fs::path& path, std::vector<std::uint8_t>& bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return !in.bad();
}

int usage(const char* why) {
  std::fprintf(stderr, "replay: %s\nusage: replay [--min-files N] DIR_OR_FILE...\n", why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t min_files = 0;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--min-files") {
      if (i + 1 >= argc) return usage("--min-files needs a number");
      const std::string n = argv[++i];
      if (n.empty() ||
          !std::all_of(n.begin(), n.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
        return usage(("--min-files must be a non-negative integer, got '" + n + "'").c_str());
      }
      min_files = std::stoul(n);
    } else {
      inputs.emplace_back(arg);
    }
  }
  if (inputs.empty()) return usage("no corpus directory or file given");

  std::size_t ran = 0;
  std::vector<std::uint8_t> bytes;
  for (const fs::path& input : inputs) {
    std::error_code ec;
    std::vector<fs::path> files;
    if (fs::is_directory(input, ec)) {
      for (const fs::directory_entry& e : fs::directory_iterator(input, ec)) {
        if (e.is_regular_file()) files.push_back(e.path());
      }
      if (ec) {
        std::fprintf(stderr, "replay: cannot list %s: %s\n", input.c_str(), ec.message().c_str());
        return 1;
      }
      if (files.size() < min_files) {
        std::fprintf(stderr, "replay: %s holds %zu files, fewer than the %zu required\n",
                     input.c_str(), files.size(), min_files);
        return 1;
      }
      std::sort(files.begin(), files.end());
    } else if (fs::is_regular_file(input, ec)) {
      files.push_back(input);
    } else {
      std::fprintf(stderr, "replay: %s is neither a directory nor a file\n", input.c_str());
      return 1;
    }
    for (const fs::path& f : files) {
      if (!read_file(f, bytes)) {
        std::fprintf(stderr, "replay: cannot read %s\n", f.c_str());
        return 1;
      }
      std::printf("replay: %s (%zu bytes)\n", f.c_str(), bytes.size());
      std::fflush(stdout);
      LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
      ++ran;
    }
  }
  std::printf("replay: ran %zu inputs\n", ran);
  return 0;
}

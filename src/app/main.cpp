// amalgam: command-line entry point.
//
//   amalgam DECK.yaml [--set key.path=value]... [--restart CHECKPOINT.h5] [--device auto|cpu|cuda]
//   (auto, the default: the GPU when one is present and the deck runs there, else the CPU)
//   amalgam check DECK.yaml [--set key.path=value]...
//   mpirun -np N amalgam DECK.yaml
//
// Exit codes: 0 done (or stopped cleanly by the wall limit / stop file), 1 failure,
// 2 bad input (deck or command line), 3 the run went unstable (last good state written).
#include <amalgam/comm/communicator.hpp>
#include <amalgam/core/config.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

const char* kUsage =
    "usage: amalgam DECK.yaml [--set key.path=value]... [--restart CHECKPOINT.h5] [--device auto|cpu|cuda]\n"
    "       amalgam check DECK.yaml [--set key.path=value]...\n"
    "       amalgam --version | --help\n"
    "Run with MPI: mpirun -np N amalgam DECK.yaml\n";

struct Args {
    bool check_only{false};
    std::string deck;
    std::vector<std::string> overrides;
    std::string restart;
    std::string device{"auto"}; //!< auto: cuda when a GPU is present and the deck runs there
};

// Returns an empty string on success, else the error message.
std::string parseArgs(int argc, char** argv, Args& a, bool& exit_now) {
    exit_now = false;
    std::vector<std::string> v(argv + 1, argv + argc);
    std::size_t i = 0;
    if (!v.empty() && v[0] == "check") { a.check_only = true; ++i; }
    if (!v.empty() && v[0] == "run") ++i;
    for (; i < v.size(); ++i) {
        const std::string& s = v[i];
        auto value = [&](const char* opt) -> std::string {
            if (i + 1 >= v.size()) throw std::runtime_error(std::string(opt) + " needs a value");
            return v[++i];
        };
        if (s == "--help" || s == "-h") { std::fputs(kUsage, stdout); exit_now = true; return ""; }
        if (s == "--version") { std::printf("amalgam %s (%s)\n", AMALGAM_VERSION, AMALGAM_GIT_HASH); exit_now = true; return ""; }
        if (s == "--set") a.overrides.push_back(value("--set"));
        else if (s.rfind("--set=", 0) == 0) a.overrides.push_back(s.substr(6));
        else if (s == "--restart") a.restart = value("--restart");
        else if (s == "--device") a.device = value("--device");
        else if (!s.empty() && s[0] == '-') return "unknown option '" + s + "'";
        else if (a.deck.empty()) a.deck = s;
        else return "more than one deck given ('" + a.deck + "' and '" + s + "')";
    }
    if (a.deck.empty()) return "no deck given";
    if (a.device != "cpu" && a.device != "cuda" && a.device != "auto")
        return "--device must be cpu, cuda or auto, got '" + a.device + "'";
    return "";
}

// Writes `text` to `path` atomically (temporary name, then rename).
void writeAtomic(const std::filesystem::path& path, const std::string& text) {
    const auto tmp = path.string() + ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary);
        if (!f) throw std::runtime_error("cannot write " + tmp);
        f << text;
        if (!f) throw std::runtime_error("write failed: " + tmp);
    }
    std::filesystem::rename(tmp, path);
}

int realMain(int argc, char** argv, const amalgam::Communicator& comm) {
    using namespace amalgam;
    Args args;
    bool exit_now = false;
    std::string err;
    try {
        err = parseArgs(argc, argv, args, exit_now);
    } catch (const std::exception& e) {
        err = e.what();
    }
    if (exit_now) return kExitOk;
    if (!err.empty()) {
        if (comm.isRoot()) std::fprintf(stderr, "amalgam: error: %s\n%s", err.c_str(), kUsage);
        return kExitBadInput;
    }

    // rank 0 reads the deck and broadcasts the text; every rank parses the same string
    std::string text, read_err;
    if (comm.isRoot()) {
        std::ifstream f(args.deck, std::ios::binary);
        if (!f) read_err = "cannot open deck '" + args.deck + "'";
        else {
            std::ostringstream ss;
            ss << f.rdbuf();
            text = ss.str();
        }
    }
    comm.broadcastString(read_err);
    if (!read_err.empty()) {
        if (comm.isRoot()) std::fprintf(stderr, "amalgam: error: %s\n", read_err.c_str());
        return kExitBadInput;
    }
    comm.broadcastString(text);
    Config cfg;
    try {
        cfg = loadDeckFromString(text, args.deck, args.overrides);
    } catch (const DeckError& e) {
        if (comm.isRoot()) std::fprintf(stderr, "%s\n", e.what());
        return kExitBadInput;
    }
    if (args.check_only) {
        if (comm.isRoot()) std::printf("%s: deck is valid\n", args.deck.c_str());
        return kExitOk;
    }

    namespace fs = std::filesystem;
    if (comm.isRoot()) {
        fs::create_directories(cfg.output.dir);
        writeAtomic(fs::path(cfg.output.dir) / (cfg.output.prefix + ".resolved.yaml"), cfg.resolved_yaml);
    }
    comm.barrier();

    Simulation sim(cfg, comm);
    if (args.device != "cpu") {
        const std::string why = sim.useCuda();
        if (!why.empty() && args.device == "cuda") {
            if (comm.isRoot()) std::fprintf(stderr, "amalgam: error: --device cuda: %s; use --device cpu\n", why.c_str());
            return kExitBadInput;
        }
        if (!why.empty() && comm.isRoot() && why.rfind("no CUDA device", 0) != 0)
            std::printf("amalgam: running on the CPU: %s\n", why.c_str());
    }
    try {
        if (args.restart.empty()) sim.initialize();
        else sim.restart(args.restart);
    } catch (const InstabilityError&) {
        return kExitUnstable;
    }
    return sim.run();
}

} // namespace

int main(int argc, char** argv) {
    const amalgam::MpiSession mpi(argc, argv);
    amalgam::Communicator comm;
    try {
        return realMain(argc, argv, comm);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "amalgam: error (rank %d): %s\n", comm.rank(), e.what());
        std::fflush(stderr);
        amalgam::Communicator::abortAll(amalgam::kExitFailure);
    }
}

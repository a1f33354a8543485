// End-to-end tests of the `amalgam` executable: exit codes and messages for bad input,
// `amalgam check`, clean stops (wall limit, stop file) with a checkpoint, unstable runs, and
// restart that ends bitwise identical to a straight run.
#include <amalgam/comm/communicator.hpp>
#include <amalgam/io/checkpoint.hpp>
#include <amalgam/particles/particles.hpp>
#include <amalgam/solver/run_state.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace fs = std::filesystem;
using namespace amalgam;

namespace {

struct Result {
    int code;
    std::string out;
};

// Runs the amalgam executable (one rank, no mpirun) with `args`; returns exit code and output.
Result runAmalgam(const std::string& args, const std::string& tag) {
    const fs::path dir = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp";
    fs::create_directories(dir);
    const fs::path log = dir / (tag + ".log");
    const std::string cmd = "cd " + dir.string() + " && OMP_NUM_THREADS=1 " + std::string(AMALGAM_EXE) + " " + args +
                            " > " + log.string() + " 2>&1";
    const int st = std::system(cmd.c_str());
    std::ifstream f(log);
    std::stringstream ss;
    ss << f.rdbuf();
    return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, ss.str()};
}

std::string writeDeck(const std::string& name, const std::string& text) {
    const fs::path dir = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp";
    fs::create_directories(dir);
    const fs::path p = dir / name;
    std::ofstream(p) << text;
    return p.string();
}

const std::string kDam = std::string(AMALGAM_SOURCE_DIR) + "/inputs/01_dambreak_2d/dambreak_2d.yaml";
// a coarse, short dam break for fast end-to-end runs
const std::string kCoarse = " --set sph.dx=0.05 --set time.output_interval=0.01 ";

} // namespace

TEST_CASE("amalgam check accepts the shipped decks and rejects bad ones with exit code 2", "[deck][cli]") {
    for (const char* deck : {"01_dambreak_2d/dambreak_2d.yaml", "02_hydrostatic_2d/hydrostatic_2d.yaml",
                             "03_dambreak_3d_spheric/dambreak_3d.yaml", "reference.yaml"}) {
        const Result r = runAmalgam("check " + std::string(AMALGAM_SOURCE_DIR) + "/inputs/" + deck, "check_ok");
        INFO(deck << ": " << r.out);
        CHECK(r.code == 0);
        CHECK(r.out.find("deck is valid") != std::string::npos);
    }
    // a misspelt key: file, line, column and the suggestion
    std::ifstream f(kDam);
    std::stringstream ss;
    ss << f.rdbuf();
    std::string text = ss.str();
    const auto pos = text.find("  kernel: wendland_c2");
    REQUIRE(pos != std::string::npos);
    text.replace(pos, std::strlen("  kernel:"), "  kernal:");
    const std::string bad = writeDeck("misspelt.yaml", text);
    const Result r = runAmalgam("check " + bad, "misspelt");
    INFO(r.out);
    CHECK(r.code == 2);
    CHECK(r.out.find("misspelt.yaml:") != std::string::npos);
    CHECK(r.out.find("kernal") != std::string::npos);
    CHECK(r.out.find("kernel") != std::string::npos);
    // the same error stops a run before any particle is made (no output folder appears)
    const Result run = runAmalgam(bad + " --set output.dir=should_not_exist", "misspelt_run");
    CHECK(run.code == 2);
    CHECK(!fs::exists(fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "should_not_exist"));
}

TEST_CASE("command-line errors give exit code 2 and the usage", "[deck][cli]") {
    Result r = runAmalgam("", "noargs");
    CHECK(r.code == 2);
    CHECK(r.out.find("usage:") != std::string::npos);
    r = runAmalgam(kDam + " --bogus", "bogus");
    CHECK(r.code == 2);
    CHECK(r.out.find("unknown option '--bogus'") != std::string::npos);
    r = runAmalgam("/nonexistent/deck.yaml", "missing");
    CHECK(r.code == 2);
    CHECK(r.out.find("cannot open deck '/nonexistent/deck.yaml'") != std::string::npos);
    r = runAmalgam(kDam + " --set sph.kernel=gaussian", "badenum");
    INFO(r.out);
    CHECK(r.code == 2);
    CHECK(r.out.find("sph.kernel") != std::string::npos);
    // --device cuda: runs on a GPU where there is one, else a clear error before any work
    r = runAmalgam(kDam + kCoarse + " --set time.end=0.01 --device cuda --set output.dir=devcuda", "devcuda");
    INFO(r.out);
    if (r.code == 0) {
        // "amalgam: running on <the GPU's name>", never the CPU fallback of --device auto
        CHECK(r.out.find("amalgam: running on ") != std::string::npos);
        CHECK(r.out.find("running on the CPU") == std::string::npos);
    } else {
        CHECK(r.code == 2);
        CHECK(r.out.find("--device cuda: no CUDA device") != std::string::npos);
    }
    r = runAmalgam(kDam + " --device tpu", "devtpu");
    CHECK(r.code == 2);
    CHECK(r.out.find("--device must be cpu, cuda or auto") != std::string::npos);
    r = runAmalgam("--version", "version");
    CHECK(r.code == 0);
    CHECK(r.out.find("amalgam ") != std::string::npos);
}

TEST_CASE("a stop file and a wall-clock limit end a run cleanly with a checkpoint", "[stability][cli]") {
    const fs::path dir = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "stopfile";
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::ofstream(dir / "STOP") << "";
    Result r = runAmalgam(kDam + kCoarse + " --set output.dir=" + dir.string(), "stopfile");
    INFO(r.out);
    CHECK(r.code == 0);
    CHECK(r.out.find("stop file found") != std::string::npos);
    CHECK(fs::exists(dir / "particles_checkpoint.h5"));
    CHECK(!fs::exists(dir / "STOP")); // consumed, so the restart does not stop at once

    const fs::path dir2 = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "walllimit";
    fs::remove_all(dir2);
    r = runAmalgam(kDam + kCoarse + " --set run.wall_limit=0.5 --set time.end=100 --set output.dir=" + dir2.string(),
                   "walllimit");
    INFO(r.out);
    CHECK(r.code == 0);
    CHECK(r.out.find("wall-clock limit") != std::string::npos);
    CHECK(fs::exists(dir2 / "particles_checkpoint.h5"));
    CHECK(fs::exists(dir2 / "particles.resolved.yaml"));
}

TEST_CASE("an unstable run stops with a message naming the particle and keeps the last good state",
          "[stability][cli]") {
    const fs::path dir = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "unstable";
    fs::remove_all(dir);
    // a sound speed far too low for the flow (Mach ~ 0.6): the density deviation check fires
    Result r = runAmalgam(kDam + kCoarse + " --set materials.water.sound_speed=10" +
                              " --set checks.max_density_deviation=0.2 --set output.dir=" + dir.string(),
                          "unstable");
    INFO(r.out);
    CHECK(r.code == 3);
    CHECK(r.out.find("particle id ") != std::string::npos);
    CHECK(r.out.find("checks.max_density_deviation") != std::string::npos);
    CHECK(fs::exists(dir / "particles_lastgood.h5"));
    // the last good state is a readable checkpoint whose densities pass the check
    Communicator comm;
    Particles p;
    RunState st;
    readCheckpoint((dir / "particles_lastgood.h5").string(), p, st, comm, 2);
    REQUIRE(p.n_owned > 0);
    bool ok = true;
    for (std::size_t i = 0; i < p.n_owned; ++i)
        if (p.kind[i] == 0 && std::abs(p.rho[i] / 1000.0 - 1) > 0.2) ok = false;
    CHECK(ok);
    CHECK(st.step > 0);

    // an initial state that already fails (hydrostatic start, same sound speed) is named as such
    const fs::path dir3 = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "badinit";
    fs::remove_all(dir3);
    r = runAmalgam(kDam + kCoarse + " --set materials.water.sound_speed=2 --set output.dir=" + dir3.string(),
                   "badinit");
    CHECK(r.code == 3);
    CHECK(r.out.find("initial state") != std::string::npos);
    CHECK(!fs::exists(dir3 / "particles_lastgood.h5"));

    // a particle flung out of the domain
    const fs::path dir2 = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "leaves";
    fs::remove_all(dir2);
    r = runAmalgam(kDam + kCoarse + " --set bodies[0].velocity=[0,60] --set output.dir=" + dir2.string(), "leaves");
    INFO(r.out);
    CHECK(r.code == 3);
    CHECK(r.out.find("left the domain") != std::string::npos);
}

TEST_CASE("a collapsing time step stops the run and names the limiter", "[stability][cli]") {
    const fs::path dir = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "dtcollapse";
    fs::remove_all(dir);
    // the dam break's dt shrinks as the flow accelerates; a ratio of 0.999 makes that a collapse
    Result r = runAmalgam(kDam + kCoarse + " --set checks.min_dt_ratio=0.999 --set output.dir=" + dir.string(),
                          "dtcollapse");
    INFO(r.out);
    CHECK(r.code == 3);
    CHECK(r.out.find("time step collapsed") != std::string::npos);
    CHECK(r.out.find("limited by") != std::string::npos);
    CHECK(fs::exists(dir / "particles_lastgood.h5"));
}

TEST_CASE("restart from a checkpoint ends bitwise identical to a straight run", "[io][restart][cli]") {
    const fs::path a = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "straight";
    const fs::path b = fs::path(AMALGAM_BINARY_DIR) / "tests" / "cli_tmp" / "restarted";
    fs::remove_all(a);
    fs::remove_all(b);
    const std::string common = kDam + " --set sph.dx=0.05 --set time.output_interval=0.05 ";
    Result r = runAmalgam(common + "--set time.end=0.2 --set output.dir=" + a.string(), "straight");
    REQUIRE(r.code == 0);
    r = runAmalgam(common + "--set time.end=0.1 --set output.dir=" + b.string(), "first_half");
    REQUIRE(r.code == 0);
    r = runAmalgam(common + "--set time.end=0.2 --set output.dir=" + b.string() + " --restart " +
                       (b / "particles_checkpoint.h5").string(),
                   "second_half");
    INFO(r.out);
    REQUIRE(r.code == 0);

    Communicator comm;
    Particles pa, pb;
    RunState sa, sb;
    readCheckpoint((a / "particles_checkpoint.h5").string(), pa, sa, comm, 2);
    readCheckpoint((b / "particles_checkpoint.h5").string(), pb, sb, comm, 2);
    CHECK(sa.step == sb.step);
    CHECK(sa.time == sb.time);
    CHECK(sa.dt == sb.dt);
    REQUIRE(pa.n_owned == pb.n_owned);
    // compare particle by particle (by global id): the slot order is an implementation detail
    auto byId = [](Particles& p) {
        std::vector<std::size_t> perm(p.n_owned);
        for (std::size_t k = 0; k < perm.size(); ++k) perm[k] = k;
        std::sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
        p.permute(perm);
    };
    byId(pa);
    byId(pb);
    CHECK(pa.id == pb.id);
    auto fa = pa.realFields(), fb = pb.realFields();
    REQUIRE(fa.size() == fb.size());
    for (std::size_t k = 0; k < fa.size(); ++k) {
        INFO("field " << fa[k].name);
        REQUIRE(fa[k].data->size() == fb[k].data->size());
        CHECK(std::memcmp(fa[k].data->data(), fb[k].data->data(), fa[k].data->size() * sizeof(real)) == 0);
    }
    // the restarted run's XDMF master lists the whole series, as the straight run's does
    CHECK(sb.outputs.size() == sa.outputs.size());
}

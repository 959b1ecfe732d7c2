// The whole chain on a 1280 x 960 rendered stage (each stage's time as a
// counter, files not written), and the cube stages on a 10,000-cube model:
// voxelize + repair + plan, against the 5 s the cube stages may take.
#include "stereocell/cubes/assembly.h"
#include "stereocell/cubes/cube_model.h"
#include "stereocell/cubes/repair.h"
#include "stereocell/pipeline/chain.h"
#include "stereocell/rectify/rectification.h"
#include "stereocell/synth/render.h"
#include "stereocell/synth/stage.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <random>

namespace stereocell::pipeline {
namespace {

struct Pair {
  cv::Mat left, right;
  StereoRig rig;
  double stage_distance_mm = 0;
};

const Pair& RenderedPair() {
  static const Pair pair = [] {
    synth::SynthRigOptions rig_options;  // 1280 x 960
    const synth::SynthRig rig = synth::RandomRig(rig_options, 1);
    const synth::Scene scene = synth::RandomStage({}, rig, 1);
    synth::RenderOptions render;
    const synth::StereoViews views = synth::RenderStereo(scene, rig, render, 7);
    Pair p;
    p.left = views.left.image;
    p.right = views.right.image;
    p.rig = rectify::WithRectification({}, rig.rig);
    p.stage_distance_mm = rig.table_from_left_translation_mm[2];
    return p;
  }();
  return pair;
}

// Rectify -> disparity -> cloud -> clean -> objects -> scene -> cubes ->
// assemble, as `stereocell run` does them (its defaults, the stage
// distance given), without writing files.
void BM_WholeChain(benchmark::State& state) {
  const Pair& p = RenderedPair();
  ChainOptions o;
  o.objects.stage_distance_mm = p.stage_distance_mm;
  std::map<std::string, double> ms;
  int runs = 0;
  for (auto _ : state) {
    const ChainResult r =
        RunChain(p.left, p.right, p.rig, o, "", nullptr, "bench");
    for (const auto& s : r.stages) ms[s.name] += s.ms;
    ++runs;
    benchmark::DoNotOptimize(r.total_ms);
  }
  for (const auto& [name, total] : ms)
    state.counters[name + "_ms"] = total / runs;
}
BENCHMARK(BM_WholeChain)->Unit(benchmark::kMillisecond)->Iterations(3);

// A table of 60 x 40 cm with blocks 2-15 cm tall on half of it, seen from
// above (tops every 2 mm, sides every 2 mm): about 10,000 cubes of 1 cm.
const PointSet& BlockCity() {
  static const PointSet cloud = [] {
    PointSet c;
    c.frame = "table";
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0, 1);
    const int nx = 12, ny = 8;  // 5 cm blocks
    std::vector<float> height(static_cast<std::size_t>(nx) * ny);
    for (auto& h : height) h = u(rng) < 0.5f ? 0.0f : 20 + 130 * u(rng);
    auto top = [&](float x, float y) {
      const int i = static_cast<int>(x / 50), j = static_cast<int>(y / 50);
      if (i < 0 || j < 0 || i >= nx || j >= ny) return 0.0f;
      return height[j * nx + i];
    };
    for (float y = -20; y < 420; y += 2) {
      for (float x = -20; x < 620; x += 2) {
        const float h = top(x, y);
        c.points.emplace_back(x, y, h);
        // A side face down to the lower neighbour, every 2 mm.
        for (float d : {2.0f, -2.0f}) {
          const float lower = std::min(top(x + d, y), top(x, y + d));
          for (float z = lower; z < h; z += 2) c.points.emplace_back(x, y, z);
        }
      }
    }
    return c;
  }();
  return cloud;
}

void BM_CubesVoxelizeRepairPlan10k(benchmark::State& state) {
  const PointSet& cloud = BlockCity();
  std::size_t cubes = 0;
  long long moves = 0;
  for (auto _ : state) {
    cubes::CubeModelOptions o;
    const cubes::CubeModel voxels = cubes::BuildCubeModel(cloud, o);
    const cubes::CubeModel model = cubes::RepairCubeModel(voxels, {});
    const cubes::AssemblyPlan plan = cubes::PlanAssembly(model, {});
    cubes = model.cubes.size();
    moves = plan.stats.moves;
    benchmark::DoNotOptimize(plan.stats.makespan_steps);
  }
  state.counters["cubes"] = static_cast<double>(cubes);
  state.counters["moves"] = static_cast<double>(moves);
}
BENCHMARK(BM_CubesVoxelizeRepairPlan10k)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace stereocell::pipeline

BENCHMARK_MAIN();

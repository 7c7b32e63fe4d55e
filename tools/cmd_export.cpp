#include <fmt/format.h>

#include "tools/commands.hpp"
#include "train/export.hpp"

namespace airlane::tools {

void add_export(CLI::App& app) {
  auto ckpt = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto* c = app.add_subcommand("export", "write a checkpoint's network as safetensors (PyTorch nn.Linear layout)");
  c->add_option("CKPT", *ckpt, "checkpoint file")->required();
  c->add_option("-o,--out", *out, "output .safetensors file")->required();
  c->callback([ckpt, out] {
    if (writes_files()) train::export_safetensors(*ckpt, *out);
    fmt::print("wrote {}\n", *out);
  });
}

}  // namespace airlane::tools

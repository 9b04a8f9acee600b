// colonflat: conformal virtual colon flattening. One executable, one subcommand per job.
#include <CLI/CLI.hpp>
#include <iostream>
#include <vector>

#include "core/common/errors.hpp"
#include "server/cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"colonflat: conformal virtual colon flattening of CT colonography"};
  app.require_subcommand(1);
  std::vector<colonflat::cli::Command> commands = {
      colonflat::cli::add_phantom_command(app), colonflat::cli::add_info_command(app),
      colonflat::cli::add_flatten_command(app), colonflat::cli::add_flatten_mesh_command(app),
      colonflat::cli::add_render_command(app),  colonflat::cli::add_views_command(app),
      colonflat::cli::add_serve_command(app),   colonflat::cli::add_prerender_command(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (const auto& run : commands)
      if (int rc = run(); rc >= 0) return rc;
    return 1;
  } catch (const colonflat::InvalidInputError& e) {
    std::cerr << "colonflat: invalid input: " << e.what() << "\n";
    return 2;
  } catch (const colonflat::IoError& e) {
    std::cerr << "colonflat: I/O error: " << e.what() << "\n";
    return 3;
  } catch (const colonflat::Error& e) {
    std::cerr << "colonflat: " << e.what() << "\n";
    return 4;
  } catch (const std::bad_alloc&) {
    std::cerr << "colonflat: out of memory\n";
    return 5;
  } catch (const std::exception& e) {
    std::cerr << "colonflat: internal error: " << e.what() << "\n";
    return 70;
  }
}

// Command-line options whose value is one of an enum's names (EnumNames in
// sail/common/enum_names.h): parsed with the command line, so a bad name
// fails before any work starts, and --help lists the valid names.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "sail/common/enum_names.h"

namespace sail::cli {

// Adds `flag` to `app`, storing the named value in *value (whose current
// value is the default shown). A name not in the enum's table is a parse
// error naming the flag and the valid names.
template <typename E>
CLI::Option* AddEnumOption(CLI::App* app, const std::string& flag, E* value,
                           const std::string& help) {
  return app
      ->add_option_function<std::string>(
          flag,
          [flag, value](const std::string& name) {
            try {
              *value = ParseEnum<E>(name);
            } catch (const Error& e) {
              throw CLI::ValidationError(flag, e.what());
            }
          },
          help + " (one of " + EnumNameList<E>() + ")")
      ->default_str(EnumName(*value));
}

}  // namespace sail::cli

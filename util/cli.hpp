// cli: the one option parser of every command (CLI11), and the conventions they share.
//
// Contract of parse(): `--help` prints the command's help to stdout and ends the command
// with status 0; a parse error (unknown option, missing or malformed value, missing
// required option) prints one line "<command>: <reason> (see --help)" to stderr and ends
// the command with that command's usage-error status. An option that is not repeatable
// keeps the last value given; a repeatable one takes one value per occurrence.
#pragma once

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

namespace rig::cli {

// --help prints the app's description first; it starts with the command's own usage line.
class UsageFirstFormatter : public CLI::Formatter {
 public:
  std::string make_usage(const CLI::App*, std::string) const override { return ""; }
};

// Sets the conventions above on a command's app. `description` is the usage line and the
// explanatory text; `footer` follows the options (exit statuses, notes).
inline void configure(CLI::App& app, const std::string& description, const std::string& footer) {
  const auto trimmed = [](std::string text) {  // the formatter puts its own line breaks
    while (!text.empty() && text.back() == '\n') text.pop_back();
    return text;
  };
  app.description(trimmed(description));
  app.footer(trimmed(footer));
  app.formatter(std::make_shared<UsageFirstFormatter>());
  app.get_formatter()->column_width(26);
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

// The one-line reason of a parse error, in the words the commands have always used for
// the two commonest mistakes. A word that is no option at all is named before a missing
// required option (CLI11 checks requirements first).
inline std::string reason(const CLI::App& app, const CLI::ParseError& error) {
  const std::vector<std::string> unparsed = app.remaining();
  const bool unknown_word_first =
      dynamic_cast<const CLI::ExtrasError*>(&error) || dynamic_cast<const CLI::RequiredError*>(&error);
  if (unknown_word_first && !unparsed.empty()) {
    const std::string& word = unparsed.front();
    return (word.starts_with("-") ? "unknown option '" : "unexpected argument '") + word + "'";
  }
  const std::string what = error.what();  // "--to: 1 required X,Y,D missing"
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&error) && what.ends_with(" missing")) {
    const auto colon = what.find(": ");
    if (colon != std::string::npos) return what.substr(0, colon) + " needs a value";
  }
  return what;
}

// Parses `args`, the words after the command's name: nullopt, or the one-line reason they
// do not parse. `--help` is not a reason: CLI::CallForHelp propagates.
inline std::optional<std::string> parse_or_reason(CLI::App& app, std::vector<std::string> args) {
  std::reverse(args.begin(), args.end());  // CLI11 takes the words last first
  try {
    app.parse(args);
  } catch (const CLI::CallForHelp&) {
    throw;
  } catch (const CLI::ParseError& e) {
    return reason(app, e);
  }
  return std::nullopt;
}

// The same for a command's entry point. nullopt: go on with the command; otherwise the
// command's exit status (see the contract above).
inline std::optional<int> parse(CLI::App& app, const std::vector<std::string>& args, int usage_error_status) {
  try {
    const auto why = parse_or_reason(app, args);
    if (!why) return std::nullopt;
    std::cerr << app.get_name() << ": " << *why << " (see --help)\n";
    return usage_error_status;
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  }
}

inline std::optional<int> parse(CLI::App& app, int argc, const char* const* argv, int usage_error_status) {
  return parse(app, std::vector<std::string>(argv + std::min(argc, 1), argv + argc), usage_error_status);
}

// One subcommand of a command with several jobs; `run` gets the words after its name and
// parses them with its own app (so `COMMAND SUB --help` is the subcommand's help).
struct Subcommand {
  std::string name;
  std::string summary;
  std::function<int(const std::vector<std::string>&)> run;
};

// `COMMAND SUB ARGS...`: picks SUB (required; `--help` lists them) and returns its status.
inline int dispatch(CLI::App& app, const std::vector<Subcommand>& subcommands, int argc, const char* const* argv,
                    int usage_error_status) {
  app.require_subcommand(1);
  for (const auto& sub : subcommands) {
    CLI::App* parser = app.add_subcommand(sub.name, sub.summary);
    parser->prefix_command();  // every word after the name is the subcommand's
    parser->set_help_flag();   // its --help too
  }
  if (argc == 2 && std::string(argv[1]) == "help") {  // `COMMAND help`, as `COMMAND --help`
    std::cout << app.help();
    return 0;
  }
  if (const auto status = parse(app, argc, argv, usage_error_status)) return *status;
  for (const auto& sub : subcommands)
    if (CLI::App* parser = app.get_subcommand(sub.name); parser->parsed()) return sub.run(parser->remaining());
  return usage_error_status;  // unreachable: require_subcommand(1)
}

// How an option's text becomes a T: the placeholder shown in --help, what the error says
// was expected, and the conversion (nullopt: malformed; or it throws CLI::ValidationError
// with a more precise one-line reason of its own).
template <class T>
struct ValueForm {
  std::string placeholder;
  std::string expected;
  std::function<std::optional<T>(const std::string&)> convert;
};

template <class T>
T convert_or_throw(const ValueForm<T>& form, const std::string& name, const std::string& word) {
  auto value = form.convert(word);
  if (!value) throw CLI::ValidationError(name + " '" + word + "': expected " + form.expected);
  return *std::move(value);
}

// An option converted by `form` into `out` (a T or a std::optional<T>); a malformed value
// fails the parse with "<name> '<text>': expected <form.expected>".
template <class T, class Out>
CLI::Option* add_converted(CLI::App& app, const std::string& name, Out& out, ValueForm<T> form,
                           const std::string& description) {
  const std::string placeholder = form.placeholder;
  auto* option = app.add_option(name, [&out, value_form = std::move(form), name](const CLI::results_t& words) {
    out = convert_or_throw(value_form, name, words.back());
    return true;
  }, description);
  return option->type_name(placeholder)->type_size(1)->expected(1);
}

// The same, repeatable: every occurrence appends one value to `out`.
template <class T>
CLI::Option* add_repeated(CLI::App& app, const std::string& name, std::vector<T>& out, ValueForm<T> form,
                          const std::string& description) {
  const std::string placeholder = form.placeholder;
  auto* option = app.add_option(name, [&out, value_form = std::move(form), name](const CLI::results_t& words) {
    for (const auto& word : words) out.push_back(convert_or_throw(value_form, name, word));
    return true;
  }, description);
  return option->type_name(placeholder)->type_size(1)->expected(1)->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

// A number that `ok` accepts, written in full (no trailing junk, no sign on an unsigned
// type); `expected` says what, with its unit, e.g. "seconds > 0".
template <class Number>
ValueForm<Number> number_form(const std::string& placeholder, const std::string& expected,
                              std::function<bool(Number)> ok = [](Number) { return true; }) {
  return {placeholder, expected, [ok](const std::string& text) -> std::optional<Number> {
            Number value{};
            const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
            if (text.empty() || error != std::errc() || end != text.data() + text.size() || !ok(value))
              return std::nullopt;
            return value;
          }};
}

// An integer in [lo, hi]: "a number lo..hi".
template <class Integer>
ValueForm<Integer> range_form(const std::string& placeholder, Integer lo, Integer hi) {
  return number_form<Integer>(placeholder, "a number " + std::to_string(lo) + ".." + std::to_string(hi),
                              [lo, hi](Integer n) { return n >= lo && n <= hi; });
}

}  // namespace rig::cli

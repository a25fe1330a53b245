#pragma once
// flexmap::Error: the one exception type of the project. Every error carries a kind (which decides
// the app's exit code) and a message that starts with its context: the file, config key path or
// sample token that caused it, e.g. "configs/smoke.yaml: model.decoder.num_layer: unknown key".
#include <stdexcept>
#include <string>

namespace flexmap {

enum class ErrorKind {
  kUsage,    // bad command line                        -> exit 2
  kConfig,   // bad configuration file or --set override  -> exit 2
  kInput,    // bad data / checkpoint / result file      -> exit 1
  kRuntime,  // anything else that failed at run time    -> exit 1
};

class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message);

  ErrorKind kind() const noexcept { return kind_; }

  // The exit code an app returns for this error (2 for usage/config, 1 otherwise).
  int exit_code() const noexcept;

  // A copy of this error with "<context>: " put in front of the message.
  Error with_context(const std::string& context) const;

 private:
  ErrorKind kind_;
};

// Shorthands that read well at the throw site.
Error usage_error(const std::string& message);
Error config_error(const std::string& source, const std::string& key_path, const std::string& message);
Error input_error(const std::string& context, const std::string& message);
Error runtime_error(const std::string& context, const std::string& message);

}  // namespace flexmap

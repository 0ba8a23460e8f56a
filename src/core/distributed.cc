// SPDX-License-Identifier: Apache-2.0
#include "apprentice/core/distributed.h"

#include <charconv>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>

#include "apprentice/core/error.h"

namespace apprentice {

std::vector<std::string> LocalCommunicator::AllGather(std::string_view local) {
  CountExchange(0.0, static_cast<int64_t>(local.size()));
  return {std::string(local)};
}

namespace {

// A launcher variable as a count >= 1, or 0 when unset or not a number.
int EnvironmentCount(const char* name) {
  const char* text = std::getenv(name);
  if (text == nullptr) return 0;
  int value = 0;
  const char* end = text + std::strlen(text);
  auto [at, ec] = std::from_chars(text, end, value);
  return ec == std::errc() && at == end && value >= 1 ? value : 0;
}

// --- error encoding: a type letter, then length-prefixed fields -----------------

void PutInt(std::string& out, int64_t v) {
  char bytes[sizeof v];
  std::memcpy(bytes, &v, sizeof v);
  out.append(bytes, sizeof v);
}

void PutText(std::string& out, std::string_view text) {
  PutInt(out, static_cast<int64_t>(text.size()));
  out.append(text);
}

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  int64_t Int() {
    int64_t v = 0;
    Need(sizeof v);
    std::memcpy(&v, bytes_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  std::string Text() {
    const int64_t n = Int();
    if (n < 0) Corrupt();
    Need(static_cast<size_t>(n));
    std::string s(bytes_.substr(at_, static_cast<size_t>(n)));
    at_ += static_cast<size_t>(n);
    return s;
  }

 private:
  void Need(size_t n) const {
    if (bytes_.size() - at_ < n) Corrupt();
  }
  // Every rank runs the same build, so a short buffer is a broken exchange.
  [[noreturn]] static void Corrupt() {
    throw Error("a process sent a truncated error report (the exchange between ranks failed)");
  }
  std::string_view bytes_;
  size_t at_ = 0;
};

}  // namespace

int LaunchedProcesses() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const int n = EnvironmentCount(name); n > 0) return n;
  }
  return 1;
}

bool StartedByLauncher() {
  return LaunchedProcesses() != 1 || std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr ||
         std::getenv("PMI_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr;
}

std::string EncodeError(const std::exception_ptr& e) {
  std::string out;
  try {
    std::rethrow_exception(e);
  } catch (const InputError& x) {
    out = "I";
    PutInt(out, static_cast<int64_t>(x.diagnostics().size()));
    for (const Diagnostic& d : x.diagnostics()) {
      PutText(out, d.where.file);
      PutInt(out, d.where.line);
      PutInt(out, d.where.column);
      PutText(out, d.where.json_pointer);
      PutText(out, d.message);
    }
  } catch (const InvalidArgument& x) {
    out = "A";
    PutText(out, x.what());
  } catch (const IoError& x) {
    out = "O";
    PutText(out, x.what());
  } catch (const Error& x) {
    out = "E";
    PutText(out, x.what());
  } catch (const std::bad_alloc&) {
    out = "M";
  } catch (const std::exception& x) {
    out = "X";
    PutText(out, x.what());
  } catch (...) {
    out = "X";
    PutText(out, "an exception that is not a std::exception");
  }
  return out;
}

std::exception_ptr DecodeError(std::string_view bytes) {
  if (bytes.empty()) return std::make_exception_ptr(Error("a process sent an empty error report"));
  Reader in(bytes.substr(1));
  switch (bytes[0]) {
    case 'I': {
      const int64_t n = in.Int();
      std::vector<Diagnostic> diagnostics;
      for (int64_t k = 0; k < n; ++k) {
        Diagnostic d;
        d.where.file = in.Text();
        d.where.line = in.Int();
        d.where.column = in.Int();
        d.where.json_pointer = in.Text();
        d.message = in.Text();
        diagnostics.push_back(std::move(d));
      }
      return std::make_exception_ptr(InputError(std::move(diagnostics)));
    }
    case 'A':
      return std::make_exception_ptr(InvalidArgument(in.Text()));
    case 'O':
      return std::make_exception_ptr(IoError(in.Text()));
    case 'E':
      return std::make_exception_ptr(Error(in.Text()));
    case 'M':
      return std::make_exception_ptr(std::bad_alloc());
    default:
      return std::make_exception_ptr(std::runtime_error(in.Text()));
  }
}

std::vector<std::string> internal_AgreedParts(Communicator& communicator,
                                              std::vector<std::string> parts) {
  for (const std::string& part : parts) {
    if (part.empty())
      throw Error("a process sent an empty part (the exchange between ranks failed)");
    if (part[0] == '\0') {
      communicator.failure_agreed_ = true;
      std::rethrow_exception(DecodeError(std::string_view(part).substr(1)));
    }
  }
  for (std::string& part : parts) part.erase(0, 1);
  return parts;
}

}  // namespace apprentice

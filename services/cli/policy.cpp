#include "policy.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

#include "comap/core/result.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/neural/model_file.hpp"

namespace comap::cli {

int run_policy_push(const PolicyPush& push) {
  // A file the planners would refuse is refused here, with the same message.
  const neural::Actor actor = neural::read_actor(push.file);
  std::ifstream in(push.file, std::ios::binary);
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw Exception(ErrorCode::kIoError, "model file '" + push.file + "' could not be read");

  msg::PolicyUpdate update;
  update.version(push.version);
  update.architecture(actor->config().architecture());
  update.model(std::move(bytes));
  update.origin("comap policy push " + push.file);

  dds::Participant participant(push.domain, "comap-policy", push.profile);
  dds::Writer<msg::PolicyUpdatePubSubType> writer(participant, dds::topics::kPolicy, dds::topics::policy());
  const auto wait = std::chrono::milliseconds(static_cast<std::int64_t>(push.wait_s * 1000));
  if (!writer.wait_for_readers(1, wait)) {
    std::fprintf(stderr, "comap policy push: no planner follows train/policy on domain %u within %.0f s; nothing sent\n",
                 push.domain, push.wait_s);
    return 1;
  }
  writer.write(update);
  const bool acknowledged = writer.wait_for_acknowledgments(wait);
  std::printf("comap policy push: version %u of %s (%zu bytes, architecture %s) %s %d planner(s) on domain %u\n",
              push.version, push.file.c_str(), update.model().size(), update.architecture().c_str(),
              acknowledged ? "delivered to" : "sent, not yet acknowledged by all of", writer.matched_readers(), push.domain);
  return acknowledged ? 0 : 1;
}

}  // namespace comap::cli

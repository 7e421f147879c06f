// The live scope's store, tuner and address rules, without a browser (tests/browser has the page).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "common/errors.hpp"
#include "reset_controller/controller_params.hpp"
#include "scope/scope_server.hpp"
#include "scope/scope_store.hpp"
#include "scope/tuner.hpp"

namespace crest::scope {
namespace {

messages::LoopSignals Block(uint64_t k, uint32_t count = 100) {
  messages::LoopSignals b{};
  b.k = k;
  b.count = count;
  for (uint32_t i = 0; i < count; ++i) {
    b.r[i] = 1e-6 * static_cast<double>(k + i);
    b.y[i] = -b.r[i];
    b.e[i] = 2.0 * b.r[i];
    b.u[i] = static_cast<double>(k + i);
    b.reset[i] = (k + i) % 7 == 0;
  }
  return b;
}

// The page's prediction carries the margins of the loop as it runs, over its band (a twentieth of
// a hertz a kilohertz of sample rate up to Nyquist): for deploy/designs/realtime_4khz.yaml those
// crest design prints as run, 44.64 deg at 50 Hz and 11.2 dB.
TEST(Prediction, CarriesTheMarginsOfTheLoopAsItRuns) {
  const auto cp = components::LoadControllerParams(
      CREST_SOURCE_DIR "/deploy/params/realtime/certified_reset_controller.yaml", 4000.0, 2);
  const nlohmann::json p = PredictionJson(cp.controller, 4000.0 / 20000.0, 4000.0 / 2.0);
  const nlohmann::json& m = p["margins"];
  ASSERT_TRUE(m.is_object()) << p.dump(2).substr(0, 400);
  EXPECT_NEAR(m["phase_margin_deg"].get<double>(), 44.64, 0.01);
  EXPECT_NEAR(m["crossover_hz"].get<double>(), 50.0, 0.05);
  EXPECT_NEAR(m["gain_margin_db"].get<double>(), 11.2, 0.05);
  EXPECT_EQ(m["form"], "loop as run, describing function of the resets");
}

TEST(ScopeStore, ServesTheLastSamplesExactlyAndDecimatesOnWholeMultiples) {
  ScopeStore store({"reset_controller"}, 20000.0, 1000);
  for (uint64_t k = 0; k < 3000; k += 100) store.Add(Block(k));
  const auto all = store.Signals(500, 1000);
  ASSERT_EQ(all["every"], 1);
  ASSERT_EQ(all["k"].size(), 500u);
  EXPECT_EQ(all["k"][0], 2500);
  EXPECT_EQ(all["next_k"], 3000);
  EXPECT_EQ(all["u"][499].get<double>(), 2999.0);
  EXPECT_EQ(all["r"][0].get<double>(), 1e-6 * 2500.0);  // the sample itself, to the last bit
  // Every reset in the window, each with its u.
  uint64_t resets = 0;
  for (uint64_t k = 2500; k < 3000; ++k) resets += k % 7 == 0;
  EXPECT_EQ(all["resets_in_window"], resets);
  ASSERT_EQ(all["resets"].size(), resets);
  EXPECT_EQ(all["resets"][0].get<uint64_t>() % 7, 0u);
  EXPECT_EQ(all["reset_u"][0].get<double>(), all["resets"][0].get<double>());
  // 1000 samples (the whole history: the ring holds 1000) in at most 300 points: every 4th, on
  // multiples of 4, so that the points do not move as the window does.
  const auto some = store.Signals(5000, 300);
  EXPECT_EQ(some["every"], 4);
  EXPECT_EQ(some["k"].size(), 250u);
  for (const auto& k : some["k"]) EXPECT_EQ(k.get<uint64_t>() % 4, 0u);
}

TEST(ScopeStore, SkipsSamplesThatNeverArrived) {
  ScopeStore store({}, 20000.0, 1000);
  store.Add(Block(0));
  store.Add(Block(200));  // 100..199 lost (realtime telemetry is best effort)
  const auto s = store.Signals(300, 1000);
  EXPECT_EQ(s["k"].size(), 200u);
  EXPECT_EQ(s["k"][100], 200);
}

TEST(ScopeStore, StatusNamesEveryComponentHeardOrNot) {
  ScopeStore store({"plant_emulator", "reset_controller"}, 20000.0);
  messages::ComponentStatus s{};
  messages::SetText(s.name, "reset_controller");
  s.state = messages::ComponentState::kRunning;
  s.late = 3;
  s.window_dropped = 2;
  s.bounds_dropped = 1;
  store.Add(s);
  messages::SetText(s.name, "launcher");  // the launcher's own status is not a component's
  store.Add(s);
  const auto j = store.Status();
  ASSERT_EQ(j["components"].size(), 2u);
  EXPECT_EQ(j["components"][0]["name"], "plant_emulator");
  EXPECT_FALSE(j["components"][0]["heard"]);
  EXPECT_EQ(j["components"][1]["state"], "running");
  EXPECT_EQ(j["components"][1]["late"], 3);
  EXPECT_EQ(j["components"][1]["dropped"], 3);
}

TEST(ScopeStore, FrequencyLinesUnwrappedInFrequencyOrderNonFiniteAsNull) {
  ScopeStore store({}, 20000.0);
  // L turning through -180 deg and on: wrapped, the phase jumps by 360 deg between lines.
  const double phases_deg[] = {-170.0, -190.0, -260.0, -350.0};
  for (int i = 3; i >= 0; --i) {  // arrive out of order
    messages::FrequencyResponse fr{};
    fr.index = static_cast<uint32_t>(i);
    fr.frequency_hz = 10.0 * (i + 1);
    const std::complex<double> l = std::polar(2.0, phases_deg[i] * M_PI / 180.0);
    fr.l_re = l.real(), fr.l_im = l.imag();
    fr.s_re = i == 2 ? std::numeric_limits<double>::quiet_NaN() : 1.0;
    fr.coherence = i == 1 ? 0.5 : 0.99;
    store.Add(fr);
  }
  const auto f = store.Frequency();
  ASSERT_EQ(f["hz"].size(), 4u);
  EXPECT_EQ(f["hz"][0], 10.0);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(f["functions"]["l"]["phase_deg"][i].get<double>(), phases_deg[i], 1e-9) << i;
  EXPECT_NEAR(f["functions"]["l"]["magnitude_db"][0].get<double>(), 20.0 * std::log10(2.0), 1e-12);
  EXPECT_TRUE(f["functions"]["s"]["magnitude_db"][2].is_null());
  EXPECT_EQ(f["functions"]["s"]["magnitude_db"].size(), 4u);  // kept in place, not dropped
  EXPECT_EQ(f["low_coherence"], nlohmann::json({false, true, false, false}));
}

class TunerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    params_ = new components::ControllerParams(components::LoadControllerParams(
        CREST_SOURCE_DIR "/deploy/params/reset_controller.yaml", 20000.0));
  }
  static void TearDownTestSuite() { delete params_; }
  static components::ControllerParams* params_;
};
components::ControllerParams* TunerTest::params_ = nullptr;

TEST_F(TunerTest, PublishesOnlyWhatTheCertificateHolds) {
  ScopeStore store({}, 20000.0);
  for (uint64_t k = 0; k < 1000; k += 100) store.Add(Block(k));
  Tuner tuner(*params_, store);
  // p = 0 on the paper's controller: the H_beta LMI has no solution (crest simulate refuses it
  // too).
  const TuneResult refused = tuner.Request(0.5, 0.0);
  EXPECT_FALSE(refused.published);
  EXPECT_NE(refused.reason.find("p = 0 is not certified"), std::string::npos) << refused.reason;
  EXPECT_FALSE(tuner.TakeOutgoing());
  for (const double bad : {std::nan(""), -0.1, 1.5}) {
    const TuneResult r = tuner.Request(0.5, bad);
    EXPECT_FALSE(r.published);
    EXPECT_NE(r.reason.find("p "), std::string::npos) << r.reason;
  }
  EXPECT_FALSE(tuner.TakeOutgoing());
  const TuneResult ok = tuner.Request(0.5, 0.25);
  ASSERT_TRUE(ok.published) << ok.reason;
  EXPECT_GE(ok.apply_k, 1000u + messages::kLoopBlockSamples);
  const auto c = tuner.TakeOutgoing();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->k, ok.apply_k);
  EXPECT_EQ(c->config_id, ok.config_id);
  EXPECT_EQ(c->kind, messages::ConfigKind::kFractions);
  EXPECT_EQ(c->p, 0.25);
  EXPECT_FALSE(tuner.TakeOutgoing());  // once
  // What runs changes with the controller's answer, not with the request.
  EXPECT_EQ(tuner.State()["p"], params_->controller.controller.p);
  messages::ConfigStatus answer{};
  answer.config_id = ok.config_id;
  answer.state = messages::ConfigState::kAccepted;
  answer.applied_at_k = ok.apply_k;
  store.Add(answer);
  const auto state = tuner.State();
  EXPECT_EQ(state["p"], 0.25);
  EXPECT_EQ(state["requests"].size(), 5u);
  EXPECT_EQ(state["requests"][4]["answer"]["applied_at_k"], ok.apply_k);
}

// A reference change is read as the parameter file's reference map is and kept within the
// supervisor's travel; what runs changes with the controller's answer.
TEST_F(TunerTest, QueuesAReferenceWithinTheTravelAndNamesABadOne) {
  ScopeStore store({}, 20000.0);
  for (uint64_t k = 0; k < 1000; k += 100) store.Add(Block(k));
  components::ControllerParams params = *params_;
  params.travel_m = 1e-4;
  Tuner tuner(params, store);
  for (const auto& [map, named] : std::vector<std::pair<std::string, std::string>>{
           {R"({"kind": "constant", "position_m": 2e-4})",
            "position_m = 0.0002 m is beyond the supervisor's travel +-0.0001 m"},
           {R"({"kind": "constant", "position_m": "near"})", "position_m"},
           {R"({"kind": "sine", "amplitude_m": 1e-6, "frequency_hz": 10001})", "Nyquist"},
           {R"({"kind": "ramp"})", "must be none, constant, step, sine or scan"},
           {R"({"kind": "constant", "position_m": 1e-6, "at": 3})", "at"}}) {
    const TuneResult r = tuner.RequestReference(map);
    EXPECT_FALSE(r.published) << map;
    EXPECT_NE(r.reason.find(named), std::string::npos) << r.reason;
  }
  EXPECT_FALSE(tuner.TakeOutgoing()) << "nothing sent for a refused reference";
  const TuneResult ok = tuner.RequestReference(R"({"kind": "constant", "position_m": 2e-6})");
  ASSERT_TRUE(ok.published) << ok.reason;
  const auto c = tuner.TakeOutgoing();
  ASSERT_TRUE(c);
  EXPECT_EQ(c->kind, messages::ConfigKind::kReference);
  EXPECT_EQ(c->document, "{kind: constant, position_m: 2e-06}");
  EXPECT_EQ(c->k, ok.apply_k);
  EXPECT_EQ(tuner.Running().reference, components::ReferenceText(params.reference));
  messages::ConfigStatus answer{};
  answer.config_id = ok.config_id;
  answer.state = messages::ConfigState::kAccepted;
  answer.applied_at_k = ok.apply_k;
  store.Add(answer);
  EXPECT_EQ(tuner.Running().reference, c->document);
  EXPECT_EQ(tuner.Running().p, params.controller.controller.p) << "p is untouched";
}

// One HTTP/1.0 GET on loopback; the status code and the body.
// One HTTP/1.0 request (method, path, Host header, extra header lines, body); the status, and the
// body of the answer (HEAD: all of it, headers included).
std::pair<int, std::string> Request(int port, const std::string& method, const std::string& path,
                                    const std::string& host, const std::string& headers,
                                    const std::string& body) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    close(fd);
    return {0, "connect failed"};
  }
  const std::string request = method + " " + path + " HTTP/1.0\r\nHost: " +
                              (host.empty() ? "127.0.0.1:" + std::to_string(port) : host) + "\r\n" +
                              headers + "\r\n" + body;
  (void)!write(fd, request.data(), request.size());
  std::string response;
  char buf[4096];
  for (ssize_t n; (n = read(fd, buf, sizeof buf)) > 0;)
    response.append(buf, static_cast<size_t>(n));
  close(fd);
  const size_t at = response.find("\r\n\r\n");
  const int status = response.size() > 12 ? std::atoi(response.c_str() + 9) : 0;
  if (method == "HEAD") return {status, response};  // all of it: headers, and a body if sent
  return {status, at == std::string::npos ? "" : response.substr(at + 4)};
}

std::pair<int, std::string> Get(int port, const std::string& path, const std::string& host = "",
                                const std::string& method = "GET") {
  return Request(port, method, path, host, "", "");
}

const std::string kToken = "0123456789abcdef0123456789abcdef";

// A POST to the tuning endpoint as the page sends it (the run's token, a JSON body).
std::pair<int, std::string> Post(int port, const std::string& path, const std::string& body,
                                 const std::string& token = kToken) {
  return Request(port, "POST", path, "",
                 (token.empty() ? std::string() : "X-Crest-Token: " + token + "\r\n") +
                     "Content-Type: application/json\r\nContent-Length: " +
                     std::to_string(body.size()) + "\r\n",
                 body);
}

// Issue 35, finding 12: any local process that sent the scope's fixed header moved the reference.
// A change now needs the run's token, which only the printed address carries; a scope without a
// tuner refuses every change.
TEST_F(TunerTest, AChangeWithoutTheRunsTokenIsRefusedAndNothingIsSent) {
  const std::string a = MakeToken(), b = MakeToken();
  EXPECT_EQ(a.size(), 32u);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos) << a;
  EXPECT_NE(a, b);
  ScopeStore store({"reset_controller"}, 20000.0, 4096);
  for (uint64_t k = 0; k < 1000; k += 100) store.Add(Block(k));
  Tuner tuner(*params_, store);
  EXPECT_THROW(ScopeServer("127.0.0.1:0", store, &tuner, {{{"deploy", "test"}}, nullptr}, "short"),
               InvalidSpec);
  ScopeServer server("127.0.0.1:0", store, &tuner, {{{"deploy", "test"}}, nullptr}, kToken);
  EXPECT_EQ(server.tuning_url(), server.url() + "?token=" + kToken);
  std::string near = kToken;
  near.back() = 'e';
  for (const std::string& token : {std::string(), near, kToken.substr(0, 31), kToken + "0",
                                   std::string("X-Crest-Scope-tune")}) {
    const auto [status, body] = Post(server.port(), "/api/tune", R"({"p": 0.25})", token);
    EXPECT_EQ(status, 403) << token << ": " << body;
    EXPECT_NE(body.find("a change needs this run's token in the header X-Crest-Token"),
              std::string::npos)
        << body;
  }
  EXPECT_FALSE(tuner.TakeOutgoing()) << "nothing sent without the token";
  const auto [status, body] = Post(server.port(), "/api/tune", R"({"p": 0.25})");
  EXPECT_EQ(status, 200) << body;
  EXPECT_TRUE(tuner.TakeOutgoing());
  // A scope that only reads (crest launch --scope without --tune, crest scope): 409, whatever the
  // token.
  ScopeServer reader("127.0.0.1:0", store, nullptr, {{{"deploy", "test"}}, nullptr});
  EXPECT_EQ(reader.tuning_url(), reader.url());
  const auto [refused, why] = Post(reader.port(), "/api/tune", R"({"p": 0.25})");
  EXPECT_EQ(refused, 409) << why;
  EXPECT_NE(why.find("this scope only reads"), std::string::npos) << why;
}

// One well-formed request nesting 2000 arrays (4 KB) overflowed a worker's stack and killed crest
// launch with SIGSEGV (issue 35, item 5): it is refused before it is parsed, and the server serves
// on.
TEST_F(TunerTest, ADeeplyNestedRequestIsRefusedAndTheServerServesOn) {
  ScopeStore store({"reset_controller"}, 20000.0, 4096);
  for (uint64_t k = 0; k < 1000; k += 100) store.Add(Block(k));
  Tuner tuner(*params_, store);  // a scope that tunes: the request reaches what parses it
  ScopeServer server("127.0.0.1:0", store, &tuner, {{{"deploy", "test"}}, nullptr}, kToken);
  ASSERT_GT(server.port(), 0);
  const std::string deep =
      "{\"reference\":" + std::string(2000, '[') + std::string(2000, ']') + "}";
  ASSERT_LE(deep.size(), 4096u) << "within the body limit: the depth is what refuses it";
  for (int i = 0; i < 3; ++i) {
    const auto [status, body] = Post(server.port(), "/api/tune", deep);
    EXPECT_EQ(status, 400) << body;
    EXPECT_NE(body.find("nests arrays and objects more than 4 deep"), std::string::npos) << body;
  }
  EXPECT_EQ(Get(server.port(), "/api/info").second, R"({"deploy":"test"})");
}

// Issue 35, finding 12: connections that open and send nothing held the server's 4 workers for
// 10 s each: 10 of them kept the page waiting 20 s, 50 had its connection reset. With 64 workers
// and 1 s for a request to arrive, the page is answered beside 200 of them (3.0 s measured; 500:
// 5.4 s; 0 s from 50 down), and they are closed by the server, not kept.
TEST_F(TunerTest, ThePageIsAnsweredBesideTwoHundredConnectionsThatSendNothing) {
  ScopeStore store({"reset_controller"}, 20000.0, 4096);
  ScopeServer server("127.0.0.1:0", store, nullptr, {{{"deploy", "test"}}, nullptr});
  std::vector<int> idle;
  for (int i = 0; i < 200; ++i) {
    const int fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(server.port()));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << i;
    idle.push_back(fd);
  }
  const auto [status, body] = Get(server.port(), "/api/info");
  EXPECT_EQ(status, 200) << body;
  EXPECT_EQ(body, R"({"deploy":"test"})");
  // The server closed the first of them (it sent nothing within the request timeout): a read
  // returns the end of the stream, not data and not a wait for ever.
  timeval wait{10, 0};
  setsockopt(idle.front(), SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait);
  char c;
  EXPECT_LE(read(idle.front(), &c, 1), 0);
  for (const int fd : idle) close(fd);
}

// The server's threads read the store while the run's thread adds to it (ThreadSanitizer runs
// this test too).
TEST_F(TunerTest, RefusesAChangeThatWouldComeAfterTheRun) {
  ScopeStore store({}, 20000.0);
  for (uint64_t k = 0; k < 1000; k += 100) store.Add(Block(k));
  Tuner tuner(*params_, store, /*run_samples=*/1100);  // at least a block ahead: 1100
  const TuneResult r = tuner.Request(0.5, 0.25);
  EXPECT_FALSE(r.published);
  EXPECT_NE(r.reason.find("the run ends at sample 1100, before the change could be applied"),
            std::string::npos)
      << r.reason;
  EXPECT_FALSE(tuner.TakeOutgoing());
}

TEST(ScopeServer, ServesWhileTheRunAdds) {
  ScopeStore store({"reset_controller"}, 20000.0, 4096);
  ScopeServer server("127.0.0.1:0", store, nullptr, {{{"deploy", "test"}}, nullptr});
  ASSERT_GT(server.port(), 0);
  std::atomic<bool> failed{false};
  std::vector<std::thread> clients;
  for (const char* path : {"/api/signals?last=300&points=100", "/api/status", "/api/frequency"}) {
    clients.emplace_back([&, path] {
      uint64_t last_k = 0;
      for (int i = 0; i < 40; ++i) {
        const auto [status, body] = Get(server.port(), path);
        const auto j = nlohmann::json::parse(body, nullptr, false);
        if (status != 200 || j.is_discarded()) failed = true;
        if (j.is_object() && j.contains("next_k")) {
          if (j["next_k"].get<uint64_t>() < last_k) failed = true;  // never goes back
          last_k = j["next_k"].get<uint64_t>();
        }
      }
    });
  }
  for (uint64_t k = 0; k < 50000; k += 100) {
    store.Add(Block(k));
    messages::FrequencyResponse fr{};
    fr.index = static_cast<uint32_t>(k / 100 % 10);
    fr.frequency_hz = 10.0 * (fr.index + 1);
    fr.coherence = 1.0;
    store.Add(fr);
  }
  for (auto& t : clients) t.join();
  EXPECT_FALSE(failed);
  EXPECT_EQ(Get(server.port(), "/api/info").second, R"({"deploy":"test"})");
  EXPECT_EQ(Get(server.port(), "/chart.min.js").first, 200);
  EXPECT_EQ(Get(server.port(), "/api/status", "rebound.example:80").first, 403);
  EXPECT_EQ(Get(server.port(), "/nothing").first, 404);
  const auto [status, body] = Get(server.port(), "/api/tune");
  EXPECT_EQ(status, 200);
  EXPECT_FALSE(nlohmann::json::parse(body)["tuning"]);
  // HEAD: GET's headers, its Content-Length, no body (an endpoint and a page alike).
  for (const char* path : {"/api/info", "/chart.min.js"}) {
    const auto [head_status, headers] = Get(server.port(), path, "", "HEAD");
    EXPECT_EQ(head_status, 200) << path;
    const std::string get_body = Get(server.port(), path).second;
    EXPECT_NE(headers.find("Content-Length: " + std::to_string(get_body.size())), std::string::npos)
        << headers;
    EXPECT_EQ(headers.find("\r\n\r\n") + 4, headers.size()) << "no body after HEAD";
  }
}

TEST(ScopeServer, ListensOnLoopbackOnly) {
  EXPECT_EQ(ParseListen("127.0.0.1:8080", "--scope"),
            std::make_pair(std::string("127.0.0.1"), 8080));
  EXPECT_EQ(ParseListen("127.0.0.2:0", "--scope").second, 0);
  for (const char* bad : {"0.0.0.0:8080", "192.168.1.2:80", "localhost:80", "127.0.0.1",
                          "127.0.0.1:x", "127.0.0.1:70000", ":80"}) {
    try {
      ParseListen(bad, "--scope");
      ADD_FAILURE() << bad << " was taken";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--scope ") + bad), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace crest::scope

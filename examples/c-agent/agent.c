// An outside agent in C: drives one kart of a pitwall race with nothing but
// the DDS topics (README.md, "The message interface"). It reads the track
// from pitwall_track, announces itself, answers every running WorldState
// with a Control for that tick (pure pursuit along its grid lane, a corner
// speed limit from the lane radii, a gap to the kart ahead), prints its own
// events from pitwall_events and leaves at PHASE_FINISHED.
//
//   CYCLONEDDS_URI='<CycloneDDS>...</CycloneDDS>' pitwall-c-agent --domain D --kart K
//       [--realtime] [--sleep-ms MS]
//
// --realtime: the race is in MODE_REALTIME (the state topic is best-effort
// there). --sleep-ms: sleep after each state, a slow reader: it misses
// states, never events.
#include <dds/dds.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "frame.h"  // idlc output of proto/frame.idl: pitwall_Frame {kart, seq, payload}
#include "proto/control.pb-c.h"
#include "proto/track_info.pb-c.h"
#include "proto/world.pb-c.h"

typedef Pitwall__Proto__TrackInfo TrackInfo;
typedef Pitwall__Proto__WorldState WorldState;
typedef Pitwall__Proto__KartState KartState;
typedef Pitwall__Proto__Event Event;

// The default physics (proto/config.proto, Physics): nothing on a topic says otherwise.
#define MIN_TURN_RADIUS 2.0  // m: steer = +-1 is a curvature of 1 / 2 m
#define TOP_SPEED 15.0       // m/s
#define MAX_BRAKE 16.0       // m/s^2 at throttle -1

typedef struct {
  uint32_t domain, kart;
  bool realtime;
  int sleep_ms;
} Options;

typedef struct {
  dds_entity_t writer;
  uint64_t seq;  // samples written, the envelope's seq
} Writer;

typedef struct {
  int states;                       // running states read
  int checkpoints, laps, rejected;  // rejected: controls refused
  uint32_t position;                // 0 until FINISH
  double finish_time;
  bool dnf;
} Tally;

static void die(const char* what, dds_return_t rc) {
  fprintf(stderr, "c-agent: %s: %s\n", what, rc < 0 ? dds_strretcode(rc) : "failed");
  exit(1);
}

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double clamp(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

// ---- DDS: one topic per name, all of type pitwall_Frame ---------------------

// depth 0: keep all.
static dds_qos_t* make_qos(bool reliable, bool transient_local, int depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT, DDS_SECS(1));
  dds_qset_durability(q, transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, depth > 0 ? DDS_HISTORY_KEEP_LAST : DDS_HISTORY_KEEP_ALL, depth);
  return q;
}

static dds_entity_t open_endpoint(dds_entity_t p, const char* topic, bool reader, dds_qos_t* q) {
  const dds_entity_t t = dds_create_topic(p, &pitwall_Frame_desc, topic, NULL, NULL);
  if (t < 0) die(topic, t);
  const dds_entity_t e = reader ? dds_create_reader(p, t, q, NULL) : dds_create_writer(p, t, q, NULL);
  if (e < 0) die(topic, e);
  dds_delete_qos(q);
  return e;
}

static void write_message(Writer* w, uint32_t key, const ProtobufCMessage* msg) {
  uint8_t buf[256];  // a Control or an Announce is a few dozen bytes
  const size_t n = protobuf_c_message_pack(msg, buf);
  pitwall_Frame f = {.kart = key, .seq = ++w->seq};
  f.payload._buffer = buf;
  f.payload._length = f.payload._maximum = (uint32_t)n;
  const dds_return_t rc = dds_write(w->writer, &f);
  if (rc < 0) die("write", rc);
}

// Takes one available sample and unpacks its payload with `desc`; NULL when
// none is waiting. Free the result with protobuf_c_message_free_unpacked.
static ProtobufCMessage* take_one(dds_entity_t reader, const ProtobufCMessageDescriptor* desc) {
  void* samples[1] = {NULL};
  dds_sample_info_t info;
  ProtobufCMessage* msg = NULL;
  while (msg == NULL && dds_take(reader, samples, &info, 1, 1) == 1) {
    const pitwall_Frame* f = samples[0];
    if (info.valid_data) msg = protobuf_c_message_unpack(desc, NULL, f->payload._length, f->payload._buffer);
    dds_return_loan(reader, samples, 1);
  }
  return msg;
}

// A waitset that wakes when any of `readers` holds data.
static dds_entity_t waitset_on(dds_entity_t p, const dds_entity_t* readers, int n) {
  const dds_entity_t ws = dds_create_waitset(p);
  for (int i = 0; i < n; ++i) dds_waitset_attach(ws, dds_create_readcondition(readers[i], DDS_ANY_STATE), 0);
  return ws;
}

// Waits up to `timeout_s` for a sample on `reader`.
static ProtobufCMessage* wait_one(dds_entity_t p, dds_entity_t reader, const ProtobufCMessageDescriptor* desc,
                                  double timeout_s) {
  const dds_entity_t ws = waitset_on(p, &reader, 1);
  ProtobufCMessage* msg = NULL;
  for (const double end = now_s() + timeout_s; msg == NULL && now_s() < end;) {
    dds_waitset_wait(ws, NULL, 0, DDS_MSECS(100));
    msg = take_one(reader, desc);
  }
  dds_delete(ws);
  return msg;
}

// ---- driving -----------------------------------------------------------------

static const KartState* find_kart(const WorldState* w, uint32_t id) {
  for (size_t i = 0; i < w->n_karts; ++i)
    if (w->karts[i]->kart == id) return w->karts[i];
  return NULL;
}

// The lane whose centre is nearest to a lateral offset from the centre line.
static size_t nearest_lane(const TrackInfo* t, double offset) {
  size_t best = 0;
  for (size_t i = 1; i < t->n_lane_offsets; ++i)
    if (fabs(t->lane_offsets[i] - offset) < fabs(t->lane_offsets[best] - offset)) best = i;
  return best;
}

// Index of the centre point nearest (x, y) among `count` points from `from`.
static size_t nearest_centre(const TrackInfo* t, size_t from, size_t count, double x, double y) {
  size_t best = from % t->n_centre;
  for (size_t k = 0; k < count; ++k) {
    const Pitwall__Proto__Point *p = t->centre[(from + k) % t->n_centre], *b = t->centre[best];
    if (hypot(p->x - x, p->y - y) < hypot(b->x - x, b->y - y)) best = (from + k) % t->n_centre;
  }
  return best;
}

// The point of the lane `offset` from the centre line, `ahead` metres along
// it from centre point i (points about a metre apart, normal from the neighbours).
static void lane_point(const TrackInfo* t, size_t i, double ahead, double offset, double* x, double* y) {
  const size_t n = t->n_centre;
  for (double d = 0; d < ahead; i = (i + 1) % n)
    d += hypot(t->centre[(i + 1) % n]->x - t->centre[i]->x, t->centre[(i + 1) % n]->y - t->centre[i]->y);
  const Pitwall__Proto__Point *prev = t->centre[(i + n - 1) % n], *next = t->centre[(i + 1) % n];
  const double dx = next->x - prev->x, dy = next->y - prev->y, len = hypot(dx, dy);
  *x = t->centre[i]->x - dy / len * offset;
  *y = t->centre[i]->y + dx / len * offset;
}

// Fastest speed now that still allows the corner speed of every curved
// section in the next 60 m (braking at 60 % of the maximum).
static double speed_limit(const TrackInfo* t, const KartState* me, size_t lane) {
  double v = TOP_SPEED;
  const size_t n = t->n_checkpoints;
  for (size_t j = 0; j < n; ++j) {
    const Pitwall__Proto__TrackCheckpoint* c = t->checkpoints[(me->checkpoint + j) % n];
    const double d = j == 0 ? 0.0 : fmod(c->s - me->s + t->length, t->length);
    if (d > 60.0) break;
    if (c->straight || lane >= c->n_lane_radius) continue;
    const double corner = sqrt(0.8 * me->lateral_limit * c->lane_radius[lane]);
    v = fmin(v, sqrt(corner * corner + 2.0 * 0.6 * MAX_BRAKE * d));
  }
  return v;
}

// No faster than a kart less than 8 m ahead in the same lane.
static double follow_limit(const WorldState* w, const KartState* me, double lane_offset, double length) {
  double v = TOP_SPEED;
  for (size_t i = 0; i < w->n_karts; ++i) {
    const KartState* o = w->karts[i];
    const double gap = fmod(o->s - me->s + length, length);
    if (o != me && gap < 8.0 && fabs(o->offset - lane_offset) < 1.0) v = fmin(v, fmax(0.0, o->speed - (8.0 - gap)));
  }
  return v;
}

typedef struct {
  size_t lane;    // the lane followed: the grid lane
  size_t cursor;  // centre point nearest the kart at the last state
  bool located;   // cursor is valid
} Driver;

static Pitwall__Proto__Control drive(const TrackInfo* t, const WorldState* w, const KartState* me, Driver* d) {
  const size_t n = t->n_centre;
  d->cursor =
      d->located ? nearest_centre(t, d->cursor + n - 10, 60, me->x, me->y) : nearest_centre(t, 0, n, me->x, me->y);
  d->located = true;
  const double offset = t->lane_offsets[d->lane];
  double tx, ty;
  lane_point(t, d->cursor, 3.0 + 0.35 * fabs(me->speed), offset, &tx, &ty);
  // Pure pursuit: the arc through the target point, in the kart's frame.
  const double dx = tx - me->x, dy = ty - me->y, c = cos(me->heading), s = sin(me->heading);
  const double fwd = c * dx + s * dy, left = -s * dx + c * dy;
  const double curvature = 2.0 * left / (fwd * fwd + left * left);
  const double target = fmin(speed_limit(t, me, d->lane), follow_limit(w, me, offset, t->length));
  Pitwall__Proto__Control ctl = PITWALL__PROTO__CONTROL__INIT;
  ctl.kart = me->kart;
  ctl.tick = w->tick;
  ctl.throttle = clamp(0.8 * (target - me->speed), -1.0, 1.0);
  ctl.steer = clamp(curvature * MIN_TURN_RADIUS, -1.0, 1.0);
  return ctl;
}

// ---- events --------------------------------------------------------------------

static void on_event(const Event* e, uint32_t me, Tally* tally) {
  if (e->kart != me) return;
  switch (e->kind) {
    case PITWALL__PROTO__EVENT__KIND__CHECKPOINT:
      ++tally->checkpoints;
      break;
    case PITWALL__PROTO__EVENT__KIND__LAP:
      ++tally->laps;
      printf("kart %u: lap %u at %.2f s\n", me, e->lap, e->time);
      break;
    case PITWALL__PROTO__EVENT__KIND__FINISH:
      tally->position = e->position;
      tally->finish_time = e->time;
      printf("kart %u: FINISH in position %u at %.3f s\n", me, e->position, e->time);
      break;
    case PITWALL__PROTO__EVENT__KIND__DNF:
      tally->dnf = true;
      printf("kart %u: DNF\n", me);
      break;
    case PITWALL__PROTO__EVENT__KIND__CONTROL_REJECTED:
      tally->rejected += (int)e->count;  // refusals since the previous such event
      printf("kart %u: CONTROL_REJECTED x%u at tick %lu: %s\n", me, e->count, (unsigned long)e->tick, e->detail);
      break;
    default:
      break;
  }
  fflush(stdout);
}

// Takes every waiting event (of every kart); returns how many.
static int take_events(dds_entity_t reader, uint32_t me, Tally* tally) {
  int n = 0;
  for (ProtobufCMessage* m; (m = take_one(reader, &pitwall__proto__event__descriptor)) != NULL; ++n) {
    on_event((const Event*)m, me, tally);
    protobuf_c_message_free_unpacked(m, NULL);
  }
  return n;
}

// ---- the agent -------------------------------------------------------------------

static Options parse_options(int argc, char** argv) {
  Options o = {.domain = 0, .kart = 0, .realtime = false, .sleep_ms = 0};
  bool have_kart = false;
  for (int i = 1; i < argc; ++i) {
    const bool value = i + 1 < argc;
    if (strcmp(argv[i], "--domain") == 0 && value)
      o.domain = (uint32_t)strtoul(argv[++i], NULL, 10);
    else if (strcmp(argv[i], "--kart") == 0 && value)
      o.kart = (uint32_t)strtoul(argv[++i], NULL, 10), have_kart = true;
    else if (strcmp(argv[i], "--sleep-ms") == 0 && value)
      o.sleep_ms = atoi(argv[++i]);
    else if (strcmp(argv[i], "--realtime") == 0)
      o.realtime = true;
    else
      have_kart = false, i = argc;
  }
  if (!have_kart) {
    fprintf(stderr, "usage: %s --domain D --kart K [--realtime] [--sleep-ms MS]\n", argv[0]);
    exit(2);
  }
  return o;
}

static void announce(Writer* w, const Options* o, uint32_t team) {
  char host[64] = "";
  gethostname(host, sizeof host - 1);
  Pitwall__Proto__Announce a = PITWALL__PROTO__ANNOUNCE__INIT;
  a.kart = o->kart;
  a.team = team;
  a.controller = "c-example";
  a.host = host;
  a.pid = (uint32_t)getpid();
  write_message(w, o->kart, &a.base);
}

static bool joined(const WorldState* w, uint32_t kart) {
  for (size_t i = 0; i < w->n_joined; ++i)
    if (w->joined[i] == kart) return true;
  return false;
}

// Answers states until PHASE_FINISHED (true) or 10 s without one (true if
// this kart had finished: the last state may be lost in real time).
static bool race(const Options* o, const TrackInfo* track, dds_entity_t ws, dds_entity_t states, dds_entity_t events,
                 Writer* announces, Writer* controls, Tally* tally) {
  const ProtobufCMessageDescriptor* desc = &pitwall__proto__world_state__descriptor;
  Driver driver = {.lane = 0, .cursor = 0, .located = false};
  double last_state = now_s(), last_announce = 0;
  bool done = false;  // this kart finished or DNF
  for (bool finished = false; !finished;) {
    dds_waitset_wait(ws, NULL, 0, DDS_MSECS(100));
    take_events(events, o->kart, tally);
    WorldState* w = (WorldState*)take_one(states, desc);
    if (!w) {
      if (now_s() - last_state > 10.0) return done;
      continue;
    }
    last_state = now_s();
    const KartState* me = find_kart(w, o->kart);
    if (w->phase == PITWALL__PROTO__PHASE__PHASE_WAITING && me) {
      driver.lane = nearest_lane(track, me->offset);  // the grid lane
      if (!joined(w, o->kart) && now_s() - last_announce > 1.0) {
        announce(announces, o, me->team);
        last_announce = now_s();
      }
    } else if (w->phase == PITWALL__PROTO__PHASE__PHASE_RUNNING && me) {
      ++tally->states;
      done = me->finished || me->dnf;
      const Pitwall__Proto__Control ctl = drive(track, w, me, &driver);
      if (!done) write_message(controls, o->kart, &ctl.base);
    }
    finished = w->phase == PITWALL__PROTO__PHASE__PHASE_FINISHED;
    protobuf_c_message_free_unpacked(&w->base, NULL);
    if (o->sleep_ms > 0) usleep((useconds_t)o->sleep_ms * 1000);
  }
  return true;
}

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  const dds_entity_t p = dds_create_participant(o.domain, NULL, NULL);  // configured by $CYCLONEDDS_URI
  if (p < 0) die("create participant", p);
  // QoS as README.md's table says: a reader asks for no more than the writer offers.
  const dds_entity_t track_reader = open_endpoint(p, "pitwall_track", true, make_qos(true, true, 1));
  const dds_entity_t states = open_endpoint(p, "pitwall_state", true, make_qos(!o.realtime, false, 1));
  const dds_entity_t events = open_endpoint(p, "pitwall_events", true, make_qos(true, true, 0));
  Writer announces = {open_endpoint(p, "pitwall_announce", false, make_qos(true, true, 1)), 0};
  // Automatic liveliness, lease 500 ms: the server sees within 1 s when this
  // process is gone (and stops waiting for it), and waits while it runs.
  dds_qos_t* control_qos = make_qos(true, false, 4);
  dds_qset_liveliness(control_qos, DDS_LIVELINESS_AUTOMATIC, DDS_MSECS(500));
  Writer controls = {open_endpoint(p, "pitwall_control", false, control_qos), 0};

  TrackInfo* track = (TrackInfo*)wait_one(p, track_reader, &pitwall__proto__track_info__descriptor, 60.0);
  if (!track || track->n_centre < 3 || track->n_lane_offsets == 0) {
    fprintf(stderr, "c-agent: no track on pitwall_track within 60 s (is the server running on domain %u?)\n", o.domain);
    return 1;
  }
  printf("kart %u: track %s, %.1f m, %zu lanes, %zu checkpoints\n", o.kart, track->spec ? track->spec->name : "?",
         track->length, track->n_lane_offsets, track->n_checkpoints);
  Tally tally = {0};
  const dds_entity_t readers[2] = {states, events};
  const bool ok = race(&o, track, waitset_on(p, readers, 2), states, events, &announces, &controls, &tally);
  // Events and states travel on different topics: collect the last events.
  for (double quiet = now_s(); now_s() - quiet < 0.5; usleep(10000))
    if (take_events(events, o.kart, &tally) > 0) quiet = now_s();
  printf("kart %u: summary: states %d checkpoints %d laps %d position %u finish_time %.3f rejected %d%s\n", o.kart,
         tally.states, tally.checkpoints, tally.laps, tally.position, tally.finish_time, tally.rejected,
         tally.dnf ? " DNF" : "");
  protobuf_c_message_free_unpacked(&track->base, NULL);
  dds_delete(p);
  if (!ok) fprintf(stderr, "c-agent: the server went silent for 10 s before the race ended\n");
  return ok ? 0 : 1;
}

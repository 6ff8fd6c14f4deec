/* colorservo — byte codecs of real pan-tilt protocols.
 *
 * Pure functions: nothing here touches a device. Two levels:
 *  - frame builders with the protocol's own units (speed codes, hundredths of a degree,
 *    VISCA units, PTU counts, quarter-microseconds), table-tested against the byte
 *    vectors of the protocols' documentation;
 *  - a protocol-independent layer in degrees and deg/s (cs_ptz_encode, cs_ptz_client)
 *    that converts with the per-protocol units of a cs_ptz_config.
 *
 * Angles: degrees, pan positive to the right, tilt positive up (as the protocol's
 * positive direction; mount-dependent signs are the caller's business). Rates: deg/s.
 *
 * Protocols and their wire formats
 *
 * Pelco-D (RS-485, usually 2400/4800/9600 8N1): 7 bytes
 *     FF addr cmd1 cmd2 data1 data2 sum,  sum = (addr+cmd1+cmd2+data1+data2) mod 256
 *   cmd2 bits: 0x02 right, 0x04 left, 0x08 up, 0x10 down; data1 pan speed, data2 tilt
 *   speed, 0x00..0x3F (0x40 = turbo, not used). Extended commands (cmd1 = 0):
 *     0x4B set pan position, 0x4D set tilt position  (data = hundredths of a degree,
 *          0..35999, big-endian; negative angles are sent as 36000 + value; 36000 is
 *          read as 0)
 *     0x51 query pan, 0x53 query tilt → replies 0x59 pan, 0x5B tilt (same frame).
 *   Address 1..255 (0 is not a receiver address).
 * Pelco-P: 8 bytes  A0 addr data1 data2 data3 data4 AF xor,  xor of the 7 bytes before.
 *   addr on the wire is camera address − 1 (camera 1 → 0x00; configured 1..32).
 *   data1..data4 carry the same cmd1 cmd2 data1 data2 as Pelco-D, including the
 *   extended position commands and replies (as Pelco Spectra domes implement them).
 * Sony VISCA (RS-232 9600 8N1): packets 8x … FF, x = camera address 1..7 (8 = broadcast)
 *   absolute  8x 01 06 02 VV WW 0Y 0Y 0Y 0Y 0Z 0Z 0Z 0Z FF  (VV pan speed, WW tilt speed,
 *             Y pan, Z tilt: 16-bit two's complement, one nibble per byte, MSB first;
 *             5-nibble-pan models send 5 pan nibbles: 20-bit two's complement)
 *   relative  8x 01 06 03 VV WW …same…                FF
 *   drive     8x 01 06 01 VV WW 0p 0t FF  p: 01 left 02 right 03 stop; t: 01 up 02 down 03 stop
 *   home      8x 01 06 04 FF
 *   inquiry   8x 09 06 12 FF → y0 50 0w 0w 0w 0w 0z 0z 0z 0z FF (y = x + 8)
 *   replies   y0 4s FF ack, y0 5s FF completion, y0 6s EE FF error (s = socket)
 *   Speeds: pan 0x01..0x18, tilt 0x01..0x14 (many heads reject 0: clamped to ≥ 1).
 *   Units per degree depend on the model (table below, cs_visca_model).
 * VISCA over IP (UDP port 52381): an 8-byte header before each VISCA packet:
 *     payload type (u16 BE: 0x0100 command, 0x0110 inquiry, 0x0111 reply),
 *     payload length (u16 BE), sequence number (u32 BE); the camera address is 1.
 * FLIR / Directed Perception PTU (ASCII, 9600 8N1 or TCP): commands end with a space
 *   or '\n'; every command is answered by one line: "*…" success, "!…" error; a query's
 *   value follows the '*' after variable spacing (terse "* 1234", verbose
 *   "* Current pan position is 1234"); with echo on the line may start with the command.
 *     PPn / TPn absolute position (counts), POn / TOn relative (counts),
 *     PSn / TSn speed (counts/s; signed in velocity mode CV, magnitude in position mode CI),
 *     H halt, PP / TP position query, PR / TR resolution query (arc-seconds per count).
 *   Counts = degrees · 3600 / resolution.
 * Pololu Maestro (compact protocol, TTL serial, baud auto-detected):
 *     84 ch low7 high7   set target, quarter-microseconds (1500 µs → 84 00 70 2E)
 *     87 ch low7 high7   set speed (0.25 µs / 10 ms units, 0 = unlimited)
 *     90 ch → lo hi      get position (quarter-microseconds, little-endian)
 *     A2                 go home
 *   Degrees ↔ µs per channel by a calibrated linear map (cs_maestro_channel).
 * ONVIF PTZ service (IP cameras; ONVIF PTZ Service Specification, SOAP 1.2 over HTTP,
 *   link "http://host:port/path", e.g. /onvif/ptz_service): one SOAP envelope per
 *   request, namespaces tptz = http://www.onvif.org/ver20/ptz/wsdl, tt =
 *   http://www.onvif.org/ver10/schema, every request carrying the profile token:
 *     GOTO   AbsoluteMove  Position PanTilt x y (PositionGenericSpace, ±1), Speed
 *            PanTilt x y (0..1 of the top rates) when a rate is given
 *     REL    RelativeMove  Translation PanTilt x y (TranslationGenericSpace)
 *     MOVE   ContinuousMove Velocity PanTilt x y (VelocityGenericSpace, ±1)
 *     STOP   Stop (PanTilt true, Zoom false)
 *     HOME   GotoHomePosition
 *     QUERY  GetStatus → PTZStatus Position PanTilt x="…" y="…"
 *   Generic-space values are clamped to ±1 (speeds to 0..1); a reported position
 *   beyond ±1.5 is not in the generic space and counts as malformed. A reply that
 *   holds a SOAP Fault counts as an error (its Reason text kept), other replies as
 *   acks.
 *   The client reads the replies' bodies as the HTTP link delivers them (link.h).
 *
 * VISCA units per degree (from the models' technical manuals)
 *   model              pan units/deg  tilt units/deg  pan nibbles  range (pan / tilt)
 *   EVI-D70            13.33          13.33           4            ±170° / −30…+90°
 *                      (F725..08DB / FE70..04B0)
 *   EVI-D30/D31        8.80           12.00           4            ±100° / ±25°
 *                      (FC90..0370 / FED4..012C)
 *   generic (PTZOptics/Minrray class, 0.0694° per unit: 170° = 0x0990, 90° = 0x0510)
 *                      14.40          14.40           4            ±170° / −30…+90°
 *   custom             cfg values     cfg values      4 or 5
 *
 * Specifications and the field: where the protocol documents and the devices or
 * client libraries differ, what the simulated heads (S, colorservo/ptzserver.h) and
 * this client (C) do. visca-over-ip 0.5.2 and pyptzcontroller 0.1.2 are PyPI client
 * libraries, run against the simulated heads by tests/interop.
 *   case                    document says                field does               we do
 *   VISCA-IP inquiry type   0x0110                       visca-over-ip: 0x0100    S: both; C: 0x0110
 *   VISCA-IP reply type     0x0111 for every reply       —                        C: any type, the reply
 *                                                                                 told by its 9x byte
 *   VISCA-IP header         always                       raw-UDP ports: none      S, C: both
 *   VISCA-IP sequence       reset 0x0200 01 → 0x0201 01; visca-over-ip resets    S: never checked;
 *                           0x0201 0F 01 when it is off  with seq 1, ignores lower C: resets after 0F 01
 *                                                        seqs in replies          (encode_resync)
 *   VISCA IF_Clear          8x 01 00 01 FF → z0 50 FF    visca-over-ip sends it   S: answered; C: an ack
 *                                                        first, under 0x0100
 *   drive speed of an axis  01..18 / 01..14              visca-over-ip: 00 when   S: 00 ok when that axis'
 *     whose dir is stop                                  dir 03 (00 00 03 03 =    dir is 03, else syntax
 *                                                        stop); tilt up to 0x18   error; tilt > 14 → 14
 *   position-move speed     01..18 / 01..14              visca-over-ip passes 00  S: 00 taken as 01
 *   tilt direction 02       down                         visca-over-ip: speed > 0 S: down (document)
 *                                                        → 02, documented "up"
 *   completion of a move    when the motion ends         —                        S: right after the ACK
 *                                                                                 (the head takes the
 *                                                                                 target at once); C: counts
 *                                                                                 ACK/completion of any
 *                                                                                 socket, in any order
 *   lens/exposure commands  camera commands              cameras execute them     S: y0 61 41 (not
 *                                                                                 executable): no lens
 *   Pelco-D address 0xFF    a receiver address           used as "all receivers"  S: broadcast, acts, never
 *                                                                                 answers (unless address
 *                                                                                 255 is configured)
 *   Pelco-D replies         4-byte general response      some receivers send it   C: takes FF addr alarms
 *                           FF addr alarms sum optional  after commands, others   sum as an ack; S: sends
 *                                                        never                    none
 *   Pelco-D queries         answered                     a head without position  C: n_unanswered counts
 *                                                        feedback never answers;  them, late replies taken
 *                                                        a busy one answers late
 *   Pelco position 36000    0..35999                     pyptzcontroller 0.1.2    S, C: 36000 = 0° (a full
 *                                                        sends tilt 0 as 36000    turn); above: rejected
 *   Pelco tilt sign         not defined                  pyptzcontroller: up as   ours: up = 0..18000;
 *                                                        36000 − 100·t (its head) its round trip still
 *                                                                                 holds (sign: the caller's)
 *   Pelco presets / aux     03/05/07, 09/0B              pyptzcontroller sends    S: presets kept, aux
 *                                                                                 logged and ignored
 *   PTU echo / verbose      EE/ED, FT/FV selectable      units configured either  S: ED FT at start, both
 *                                                        way                      modes; C: reply at the
 *                                                                                 first '*' or '!'
 *   PTU out-of-range PP     "! Maximum allowable …"      —                        S: same, not executed
 *   Maestro framing         compact (84 …) or Pololu     the common maestro.py    S: both (device 12);
 *                           (AA dev 04 …)                uses Pololu, device 12   C: compact
 *   Maestro target 0        pulses off                   servo goes limp          S: that axis holds
 *   ONVIF action            SOAP 1.2: action= in the     ipycam 1.3.0: SOAPAction C: none; the body's
 *                           Content-Type (optional)      header, else the request element names it
 *                                                        element's name in the body
 *   ONVIF connection        HTTP/1.1, kept alive         ipycam (http.server):    C: one request per
 *                                                        HTTP/1.0, closes         connection
 *   ONVIF profile token     from GetProfiles             ipycam ignores it        C: onvif_profile as set
 * (S: none for ONVIF; its client is run against ipycam, tests/interop/onvif-camera.sh.)
 */
#ifndef COLORSERVO_PTZ_H
#define COLORSERVO_PTZ_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  CS_PTZ_PELCO_D = 0,
  CS_PTZ_PELCO_P,
  CS_PTZ_VISCA,
  CS_PTZ_VISCA_IP,
  CS_PTZ_FLIR_PTU,
  CS_PTZ_MAESTRO,
  CS_PTZ_ONVIF,
  CS_PTZ_N_PROTOCOLS
} cs_ptz_protocol;

/* "pelco-d", "pelco-p", "visca", "visca-ip", "flir-ptu", "maestro", "onvif";
 * "invalid" else. */
const char *cs_ptz_protocol_name (cs_ptz_protocol p);
/* Inverse of cs_ptz_protocol_name; CS_ERR_ARG for an unknown name or NULL. */
cs_status cs_ptz_protocol_from_name (const char *name, cs_ptz_protocol *out);

typedef enum {
  CS_VISCA_GENERIC = 0,
  CS_VISCA_EVI_D70,
  CS_VISCA_EVI_D30,
  CS_VISCA_CUSTOM,      /* units and nibbles from cs_ptz_config */
} cs_visca_model;

/* One Maestro servo channel: µs = us_min + (deg − deg_min)·(us_max − us_min)/(deg_max − deg_min). */
typedef struct {
  int channel;          /* 0..23 */
  double us_min, us_max;    /* pulse widths (µs, 64..4000) at deg_min and deg_max */
  double deg_min, deg_max;  /* the angles they produce (deg_max ≠ deg_min) */
} cs_maestro_channel;

typedef struct {
  cs_ptz_protocol protocol;
  int address;          /* Pelco-D 1..255, Pelco-P 1..32, VISCA 1..7; ignored otherwise */
  /* Pelco-D/P and VISCA speed codes are linear in rate: top code ↔ max_rate. */
  double pan_max_rate, tilt_max_rate;   /* deg/s at the top speed code (> 0) */
  /* VISCA */
  cs_visca_model visca_model;
  double visca_pan_units, visca_tilt_units;  /* per degree, CS_VISCA_CUSTOM only */
  int visca_pan_nibbles;                     /* 4 or 5, CS_VISCA_CUSTOM only */
  /* FLIR PTU resolution, arc-seconds per count (> 0); a PR/TR reply updates a client. */
  double flir_pan_res, flir_tilt_res;
  /* Maestro */
  cs_maestro_channel maestro_pan, maestro_tilt;
  /* ONVIF: the media profile's token, and the degrees at the generic spaces' ±1
   * (position x, y = pan / onvif_pan_range, tilt / onvif_tilt_range; velocity ±1 =
   * pan_max_rate, tilt_max_rate) */
  char onvif_profile[64];
  double onvif_pan_range, onvif_tilt_range;   /* > 0 */
} cs_ptz_config;

/* Defaults for a protocol: address 1, 60 deg/s top rates (VISCA: 100/90 deg/s),
 * generic VISCA units, PTU-D46 resolution 185.1428"/count, Maestro channels 0 (pan) and
 * 1 (tilt) at 1000…2000 µs ↔ −90…+90°, ONVIF profile "Profile_1" with ±1 = ±180° pan
 * and ±90° tilt. CS_ERR_ARG for an unknown protocol. */
cs_status cs_ptz_config_default (cs_ptz_protocol protocol, cs_ptz_config *cfg);
/* CS_OK when every field the protocol uses is in range, CS_ERR_ARG otherwise. */
cs_status cs_ptz_config_validate (const cs_ptz_config *cfg);

/* VISCA units per degree and pan nibble count of cfg's model. */
void cs_visca_units (const cs_ptz_config *cfg, double *pan_units, double *tilt_units,
    int *pan_nibbles);

/* ---- Pelco-D / Pelco-P frame builders ------------------------------------------- */

#define CS_PELCO_D_LEN 7
#define CS_PELCO_P_LEN 8
#define CS_PELCO_RIGHT 0x02
#define CS_PELCO_LEFT 0x04
#define CS_PELCO_UP 0x08
#define CS_PELCO_DOWN 0x10
#define CS_PELCO_SET_PRESET 0x03
#define CS_PELCO_CLEAR_PRESET 0x05
#define CS_PELCO_GO_PRESET 0x07
#define CS_PELCO_SET_AUX 0x09
#define CS_PELCO_CLEAR_AUX 0x0B
#define CS_PELCO_BROADCAST 0xFF
#define CS_PELCO_SET_PAN 0x4B
#define CS_PELCO_SET_TILT 0x4D
#define CS_PELCO_QUERY_PAN 0x51
#define CS_PELCO_QUERY_TILT 0x53
#define CS_PELCO_REPLY_PAN 0x59
#define CS_PELCO_REPLY_TILT 0x5B
#define CS_PELCO_MAX_SPEED 0x3F

/* Writes one Pelco-D frame (7 bytes) into out. address 1..255 → CS_ERR_ARG otherwise. */
cs_status cs_pelco_d_frame (int address, uint8_t cmd1, uint8_t cmd2, uint8_t data1,
    uint8_t data2, uint8_t out[CS_PELCO_D_LEN]);
/* Writes one Pelco-P frame (8 bytes); address is the camera address 1..32. */
cs_status cs_pelco_p_frame (int address, uint8_t cmd1, uint8_t cmd2, uint8_t data1,
    uint8_t data2, uint8_t out[CS_PELCO_P_LEN]);
/* Checks one frame of the given protocol (length, sync bytes, checksum) and returns
 * its fields (any pointer may be NULL). CS_ERR_FORMAT on any defect. */
cs_status cs_pelco_parse_frame (cs_ptz_protocol protocol, const uint8_t *frame,
    size_t len, int *address, uint8_t *cmd1, uint8_t *cmd2, uint8_t *data1,
    uint8_t *data2);
/* Degrees ↔ hundredths 0..35999 (negative angles wrap to 36000 + v; decoding maps
 * values above 18000 back to negative angles). */
uint16_t cs_pelco_deg_to_wire (double deg);
double cs_pelco_wire_to_deg (uint16_t v);
/* deg/s → speed code 0..0x3F (non-zero rates give ≥ 1). */
uint8_t cs_pelco_speed_code (double rate, double max_rate);

/* ---- VISCA ------------------------------------------------------------------------ */

#define CS_VISCA_MAX_PACKET 16
#define CS_VISCA_PAN_SPEED_MAX 0x18
#define CS_VISCA_TILT_SPEED_MAX 0x14
#define CS_VISCA_IP_HEADER 8
#define CS_VISCA_IP_PORT 52381
#define CS_VISCA_IP_COMMAND 0x0100
#define CS_VISCA_IP_INQUIRY 0x0110
#define CS_VISCA_IP_REPLY 0x0111

/* Absolute (relative = false) or relative pan-tilt position packet. pan/tilt are
 * VISCA units (signed, must fit pan_nibbles·4 bits / 16 bits); speeds are clamped to
 * 1..0x18 / 1..0x14. Returns the packet length (15 or 16) or a negative cs_status. */
int cs_visca_pos (int address, bool relative, int pan_speed, int tilt_speed,
    int32_t pan, int32_t tilt, int pan_nibbles, uint8_t *out, size_t cap);
/* Drive packet: pan_dir/tilt_dir −1 left/down, 0 stop, +1 right/up. Returns 9. */
int cs_visca_drive (int address, int pan_speed, int tilt_speed, int pan_dir,
    int tilt_dir, uint8_t *out, size_t cap);
/* Home packet (5 bytes) and position inquiry (5 bytes). */
int cs_visca_home (int address, uint8_t *out, size_t cap);
int cs_visca_pos_inquiry (int address, uint8_t *out, size_t cap);
/* Parses a position inquiry reply (11 bytes, or 12 with a 5-nibble pan) from the camera
 * at address; every nibble byte must have its high nibble 0. CS_ERR_FORMAT otherwise. */
cs_status cs_visca_parse_pos_reply (int address, const uint8_t *pkt, size_t len,
    int pan_nibbles, int32_t *pan, int32_t *tilt);
/* Prepends the VISCA-over-IP header: out = header(type, len, seq) + payload. Returns
 * the total length or a negative cs_status. */
int cs_visca_ip_wrap (uint16_t type, uint32_t seq, const uint8_t *payload, size_t len,
    uint8_t *out, size_t cap);
/* Splits a datagram: checks the header (known type, length matching n − 8). */
cs_status cs_visca_ip_unwrap (const uint8_t *dgram, size_t n, uint16_t *type,
    uint32_t *seq, const uint8_t **payload, size_t *len);

/* ---- FLIR / DP PTU ---------------------------------------------------------------- */

/* Degrees ↔ counts at res arc-seconds per count (rounded to the nearest count). */
int32_t cs_flir_deg_to_counts (double deg, double res);
double cs_flir_counts_to_deg (int32_t counts, double res);
/* Parses one reply line (without or with trailing "\r\n"): *ok = true for '*', false
 * for '!'; *has_value and *value give the first number after the '*' (may be a
 * decimal for resolution replies). Any pointer except line may be NULL.
 * CS_ERR_FORMAT when the line holds neither '*' nor '!', or a number is malformed. */
cs_status cs_flir_parse_reply (const char *line, size_t len, bool *ok, bool *has_value,
    double *value);

/* ---- Pololu Maestro --------------------------------------------------------------- */

/* 84 ch low high for a target in quarter-µs (0..16383). Returns 4. */
int cs_maestro_set_target (int channel, uint16_t quarter_us, uint8_t *out, size_t cap);
/* 87 ch low high (speed units 0.25 µs/10 ms, 0..16383). Returns 4. */
int cs_maestro_set_speed (int channel, uint16_t speed, uint8_t *out, size_t cap);
/* 90 ch. Returns 2. */
int cs_maestro_get_position (int channel, uint8_t *out, size_t cap);
/* Channel angle ↔ quarter-µs (clamped to the calibrated range). */
uint16_t cs_maestro_deg_to_qus (const cs_maestro_channel *ch, double deg);
double cs_maestro_qus_to_deg (const cs_maestro_channel *ch, uint16_t qus);

/* ---- Protocol-independent layer (degrees) ----------------------------------------- */

typedef enum {
  CS_PTZ_REQ_GOTO = 0,   /* absolute (pan, tilt) at (pan_rate, tilt_rate), 0 = default */
  CS_PTZ_REQ_REL,        /* relative (pan, tilt) — VISCA, FLIR; CS_ERR_UNSUPPORTED else */
  CS_PTZ_REQ_MOVE,       /* velocity (pan_rate, tilt_rate) */
  CS_PTZ_REQ_STOP,
  CS_PTZ_REQ_HOME,
  CS_PTZ_REQ_QUERY,      /* position query */
} cs_ptz_req_type;

typedef struct {
  cs_ptz_req_type type;
  double pan, tilt;          /* deg */
  double pan_rate, tilt_rate;  /* deg/s */
} cs_ptz_request;

#define CS_PTZ_MAX_ENCODED 1024 /* longest byte sequence one request encodes to (an
                                   ONVIF SOAP request; the byte protocols ≤ 64) */

/* Encodes a request as the byte sequence to send (several frames where the protocol
 * needs them, e.g. Pelco set pan + set tilt). seq is the VISCA-over-IP sequence number
 * (ignored by others). Returns the number of bytes written (≤ CS_PTZ_MAX_ENCODED),
 * CS_ERR_ARG (bad cfg / non-finite values / cap too small), CS_ERR_UNSUPPORTED.
 * Maestro STOP needs the current position: it is taken from req->pan/tilt. */
int cs_ptz_encode (const cs_ptz_config *cfg, const cs_ptz_request *req, uint32_t seq,
    uint8_t *buf, size_t cap);

/* ---- Client: encode requests and parse replies of one byte stream ------------------ */

typedef struct cs_ptz_client cs_ptz_client;

typedef struct {
  double pan, tilt;       /* deg, valid when have_pan / have_tilt */
  bool have_pan, have_tilt;
  unsigned n_acks;        /* command acknowledgements seen (VISCA ack/completion, PTU '*') */
  unsigned n_errors;      /* error replies (VISCA y0 6s, VISCA-IP 0x0201 0F xx, PTU '!') */
  unsigned n_bad;         /* bytes or frames rejected as malformed */
  /* Position queries sent minus complete poses received, never below 0: a head that
   * answers late brings it back down, one that never answers lets it grow. */
  unsigned n_unanswered;
  /* The latest error reply: VISCA's error code EE (y0 6s EE FF), 0x0F01/0x0F02 for
   * VISCA-IP control errors, 0 for PTU '!' lines; and its meaning in English
   * ("syntax error", "PTU: Illegal command", …). Empty before the first error. */
  int last_error;
  char last_error_text[64];
} cs_ptz_feedback;

/* Meaning of a VISCA error code (01 message length, 02 syntax, 03 command buffer full,
 * 04 command canceled, 05 no socket, 41 command not executable); "unknown error"
 * for others. */
const char *cs_visca_error_name (int code);

/* The client copies cfg. */
cs_status cs_ptz_client_create (const cs_ptz_config *cfg, cs_ptz_client **out);
void cs_ptz_client_destroy (cs_ptz_client *c);
/* Forgets partial replies, expectations, a pending VISCA-IP resync and the
 * unanswered-query count (after a reconnect); the other feedback stays. */
void cs_ptz_client_reset (cs_ptz_client *c);
/* As cs_ptz_encode, with the client's own VISCA-IP sequence counter; records the
 * replies to expect (needed by FLIR and Maestro, whose replies carry no tag). */
int cs_ptz_client_encode (cs_ptz_client *c, const cs_ptz_request *req, uint8_t *buf,
    size_t cap);
/* Bytes to send first on a new connection: FLIR asks for the resolution (PR/TR), VISCA
 * over IP resets the sequence number (0x0200 / 0x01, answered 0x0201); 0 bytes for
 * the others. Returns the length or a negative cs_status. */
int cs_ptz_client_encode_init (cs_ptz_client *c, uint8_t *buf, size_t cap);
/* Bytes to send before the next request, 0 when none: after a VISCA-over-IP camera
 * reported a sequence-number error (control reply 0x0201 0F 01) this is the sequence
 * reset of cs_ptz_client_encode_init, and the counter restarts at 1. Returns the
 * length or a negative cs_status. */
int cs_ptz_client_encode_resync (cs_ptz_client *c, uint8_t *buf, size_t cap);
/* Feeds received bytes (any chunking) and updates the feedback read by
 * cs_ptz_client_feedback (cumulative since create: have_pan/have_tilt stay true once a
 * value arrived; the position is the latest). Returns CS_OK, or CS_ERR_ARG for NULL
 * with n > 0. Malformed input is skipped (counted in n_bad), never misread; replies
 * nobody asked for (FLIR, Maestro) are not taken as positions. */
cs_status cs_ptz_client_feed (cs_ptz_client *c, const uint8_t *in, size_t n);
/* Latest feedback; *pose_seq increments each time a complete (pan, tilt) pair arrived. */
void cs_ptz_client_feedback (const cs_ptz_client *c, cs_ptz_feedback *fb,
    uint32_t *pose_seq);
/* The configuration in use (FLIR resolutions updated from PR/TR replies). */
const cs_ptz_config *cs_ptz_client_config (const cs_ptz_client *c);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_PTZ_H */

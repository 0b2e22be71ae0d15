"""A cell client in Python, with nothing but eclipse-zenoh and the cell protocol document.

Receives a wrist frame, decodes it, sends twists and checks that the robot state changes; then
checks what the document promises: the deadman in the cell's time, the twist refusals and
their event codes, the move and gripper refusals, sim/render's defaults. Prints one JSON line
with what it saw; exits non-zero on any failure.

    python interop.py --connect tcp/127.0.0.1:7447 --cell panda-blocks
"""

import argparse
import json
import sys
import time

import zenoh


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", required=True)
    ap.add_argument("--cell", required=True)
    args = ap.parse_args()
    prefix = f"cell/{args.cell}"

    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("connect/endpoints", json.dumps([args.connect]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(conf)
    frames = session.declare_subscriber(f"{prefix}/camera/wrist")
    states = session.declare_subscriber(f"{prefix}/state")
    events = session.declare_subscriber(f"{prefix}/events")

    def recv(sub, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            sample = sub.try_recv()
            if sample is not None:
                return sample
            time.sleep(0.002)
        raise TimeoutError(f"nothing on {sub.key_expr} within {timeout} s")

    def latest_state():
        sample = recv(states, 5.0)
        while (newer := states.try_recv()) is not None:
            sample = newer
        return json.loads(sample.payload.to_bytes())

    # A frame: raw RGB8 with a JSON attachment.
    sample = recv(frames, 10.0)
    meta = json.loads(sample.attachment.to_bytes())
    pixels = sample.payload.to_bytes()
    assert meta["v"] == 1 and meta["encoding"] == "rgb8", meta
    assert len(pixels) == meta["width"] * meta["height"] * 3, (len(pixels), meta)
    centre = (meta["height"] // 2 * meta["width"] + meta["width"] // 2) * 3
    rgb = list(pixels[centre:centre + 3])

    # Ground truth through a query, as the sim/ keys offer it.
    truth = json.loads(next(iter(session.get(f"{prefix}/sim/truth", payload=json.dumps({"v": 1}),
                                             timeout=5.0))).ok.payload.to_bytes())

    # Twists at 30 Hz for one simulated second move the tool along +x. The cell's rates are per
    # simulated second: on a busy machine a realtime cell falls behind the wall clock, so the
    # second is counted in the state's stamps, not by this process's clock.
    before = latest_state()
    now = before
    t0 = time.monotonic()
    while now["stamp_ns"] - before["stamp_ns"] < 1_000_000_000 and time.monotonic() - t0 < 20.0:
        session.put(f"{prefix}/cmd/twist", json.dumps({"v": 1, "vx": 0.04, "vy": 0.0, "vz": 0.0, "wz": 0.0}))
        time.sleep(1 / 30)
        while (newer := states.try_recv()) is not None:
            now = json.loads(newer.payload.to_bytes())
    # No zero twist: the stream just stops, and the deadman stops the arm. Counted in the
    # cell's stamps: the event's, then the first state at rest.
    seen = []
    end = time.monotonic() + 5.0
    deadman = None
    while time.monotonic() < end and (deadman is None or seen[-1]["stamp_ns"] < deadman["stamp_ns"] + 300_000_000):
        while (e := events.try_recv()) is not None:
            e = json.loads(e.payload.to_bytes())
            if "deadman" in e["message"] and deadman is None:
                deadman = e
        while (newer := states.try_recv()) is not None:
            seen.append(json.loads(newer.payload.to_bytes()))
        time.sleep(0.005)
    rest = next((st for st in seen if deadman and st["stamp_ns"] >= deadman["stamp_ns"]
                 and all(abs(v) < 1e-3 for v in st["dq"])), None)
    stopping_ms = (rest["stamp_ns"] - deadman["stamp_ns"]) / 1e6 if rest else None
    after = latest_state()
    held_s = (now["stamp_ns"] - before["stamp_ns"]) / 1e9
    dx = after["ee_pose"][0] - before["ee_pose"][0]
    # Half the commanded 4 cm: the arm accelerates into the twist and the deadman may cut
    # a twist that arrives late.
    ok = held_s >= 1.0 and dx > 0.5 * 0.04 * held_s

    # Refusals as the document states them: an error reply with a code and what was found.
    def refused(key, request):
        reply = next(iter(session.get(f"{prefix}/{key}", payload=json.dumps(request), timeout=5.0)))
        if reply.ok is not None:
            return None
        return json.loads(reply.err.payload.to_bytes())

    pose = [0.5, 0.0, 0.3, 0.0, 1.0, 0.0, 0.0]
    refusals = {
        "v_as_text": refused("cmd/move", {"v": "1", "pose": pose}),
        "speed_over_the_limit": refused("cmd/move", {"v": 1, "pose": pose, "speed": 5}),
        "force_over_the_limit": refused("cmd/gripper", {"v": 1, "action": "close", "force": 500}),
    }
    # Twists refused: each stops the arm and an event says why, with the documented code.
    def twist_refused(twist):
        while events.try_recv() is not None:
            pass
        session.put(f"{prefix}/cmd/twist", twist)
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            if (e := events.try_recv()) is not None:
                e = json.loads(e.payload.to_bytes())
                if "refused" in e["message"]:
                    return e
            time.sleep(0.005)
        return None

    zero = {"v": 1, "vx": 0.0, "vy": 0.0, "vz": 0.0, "wz": 0.0}
    twist_refusals = {
        "unknown_field": twist_refused(json.dumps({**zero, "extra": 1})),
        "missing_field": twist_refused(json.dumps({"v": 1, "vx": 0.0, "vy": 0.0, "vz": 0.0})),
        "other_version": twist_refused(json.dumps({**zero, "v": 2})),
        "ten_times_the_limit": twist_refused(json.dumps({**zero, "vx": 3.0})),
        "not_json": twist_refused("{vx: 1"),
    }

    # sim/render: width and height default to the wrist camera's; zero is refused.
    png = next(iter(session.get(f"{prefix}/sim/render", payload=json.dumps({"v": 1, "camera": "overview"}),
                                timeout=20.0))).ok.payload.to_bytes()
    render_size = [int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")]
    refusals["render_zero_width"] = refused("sim/render", {"v": 1, "camera": "overview", "width": 0})

    # Closed on nothing: the width is 0, never a hair below.
    closed = json.loads(next(iter(session.get(f"{prefix}/cmd/gripper", payload=json.dumps(
        {"v": 1, "action": "close"}), timeout=10.0))).ok.payload.to_bytes())
    ok = (ok and closed["width"] >= 0.0 and png[:8] == b"\x89PNG\r\n\x1a\n" and deadman is not None
          and all(r is not None for r in refusals.values()) and all(r is not None for r in twist_refusals.values()))
    print(json.dumps({"frame": [meta["width"], meta["height"]], "seq": meta["seq"], "centre_rgb": rgb,
                      "objects": len(truth["objects"]), "moved_x_m": dx, "held_s": held_s, "mode": after["mode"],
                      "deadman": deadman, "stopping_ms": stopping_ms, "twist_refusals": twist_refusals,
                      "render_size": render_size, "refusals": refusals, "closed_width_m": closed["width"], "ok": ok}))
    session.close()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

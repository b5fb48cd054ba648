#!/usr/bin/env python3
"""Writes an ARGoS 3 experiment file (.argos) for the walker cross-check.

  scene.py rooms SCENE.txt SEED SECONDS NOISE LIB > trial.argos   # a trial of fcmsim's
  scene.py wall APPROACH_DEG LIB > wall.argos                     # one approach to a wall

SCENE.txt is what `cargo run --release --example walker -- --argos-scenes DIR` writes for a
seed: the walls (fcmsim's boxes, its four boundary boxes included), cylinders, target, rooms
and the start pose, in metres and radians. Boxes and cylinders are 0.2 m high (the e-puck's
IR ring is at 0.06 m); the 2D dynamics engine with its defaults (10 iterations a tick).
"""
import math
import sys


def header(seconds, seed, lib, noise):
    return f"""<?xml version="1.0" ?>
<argos-configuration>
  <framework>
    <system threads="0" />
    <experiment length="{seconds}" ticks_per_second="10" random_seed="{seed}" />
  </framework>
  <controllers>
    <fcmsim_walker id="walker" library="{lib}">
      <actuators>
        <differential_steering implementation="default" />
      </actuators>
      <sensors>
        <epuck_proximity implementation="default" show_rays="false" noise_level="{noise}" />
      </sensors>
      <params />
    </fcmsim_walker>
  </controllers>
"""


def footer():
    return """  <physics_engines>
    <dynamics2d id="dyn2d" />
  </physics_engines>
  <media />
</argos-configuration>
"""


def box(i, x0, y0, x1, y1):
    return (f'    <box id="w{i}" size="{x1 - x0},{y1 - y0},0.2" movable="false">'
            f'<body position="{(x0 + x1) / 2},{(y0 + y1) / 2},0" orientation="0,0,0" /></box>\n')


def epuck(x, y, heading):
    return (f'    <e-puck id="ep0"><body position="{x},{y},0" orientation="{math.degrees(heading)},0,0" />'
            f'<controller config="walker" /></e-puck>\n')


def rooms(scene, seed, seconds, noise, lib):
    walls, cyls, rects = [], [], []
    target = start = size = None
    for line in open(scene):
        f = line.split()
        if not f:
            continue
        v = [float(x) for x in f[1:]]
        if f[0] == "arena":
            size = v
        elif f[0] == "wall":
            walls.append(v)
        elif f[0] == "cylinder":
            cyls.append(v)
        elif f[0] == "target":
            target = v
        elif f[0] == "room":
            rects.append(v)
        elif f[0] == "start":
            start = v
    out = header(seconds, seed, lib, noise)
    room_text = "; ".join(" ".join(str(c) for c in r) for r in rects)
    out += (f'  <loop_functions library="{lib}" label="fcmsim_walker_loop">\n'
            f'    <params mode="rooms" rooms="{room_text}" target="{target[0]} {target[1]} {target[2]}" />\n'
            f'  </loop_functions>\n')
    w, h = size
    out += f'  <arena size="{w + 2},{h + 2},1" center="{w / 2},{h / 2},0.5">\n'
    for i, b in enumerate(walls):
        out += box(i, *b)
    for i, (x, y, r) in enumerate(cyls):
        out += (f'    <cylinder id="c{i}" radius="{r}" height="0.2" movable="false">'
                f'<body position="{x},{y},0" orientation="0,0,0" /></cylinder>\n')
    out += epuck(*start)
    out += "  </arena>\n" + footer()
    return out


def wall(approach, lib):
    out = header(120, 1, lib, 0)
    out += (f'  <loop_functions library="{lib}" label="fcmsim_walker_loop">\n'
            f'    <params mode="wall" />\n  </loop_functions>\n')
    out += '  <arena size="10,5,1" center="4,1.5,0.5">\n'
    # fcmsim's empty 8 x 3 m scene: its boundary boxes just outside the arena.
    out += box(0, -0.5, -0.5, 8.5, 0.0) + box(1, -0.5, 3.0, 8.5, 3.5)
    out += box(2, -0.5, 0.0, 0.0, 3.0) + box(3, 8.0, 0.0, 8.5, 3.0)
    out += epuck(0.5, 0.3 + 0.035, -math.radians(approach))
    out += "  </arena>\n" + footer()
    return out


if __name__ == "__main__":
    a = sys.argv[1:]
    if a[:1] == ["rooms"] and len(a) == 6:
        sys.stdout.write(rooms(a[1], int(a[2]), a[3], a[4], a[5]))
    elif a[:1] == ["wall"] and len(a) == 3:
        sys.stdout.write(wall(float(a[1]), a[2]))
    else:
        sys.exit(__doc__)

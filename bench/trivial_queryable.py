"""A trivial zenoh queryable in its own process, the peer the vehicle's commands are timed against.

Usage: python trivial_queryable.py ENDPOINT KEY
"""

import json
import signal
import sys
import threading

import zenoh

config = zenoh.Config()
config.insert_json5("mode", '"peer"')
config.insert_json5("connect/endpoints", json.dumps([sys.argv[1]]))
config.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
config.insert_json5("scouting/multicast/enabled", "false")
stop = threading.Event()
signal.signal(signal.SIGTERM, lambda *_: stop.set())
session = zenoh.open(config)
queryable = session.declare_queryable(sys.argv[2], lambda q: q.reply(q.key_expr, b'{"ok":true}'))
stop.wait()
queryable.undeclare()
session.close()

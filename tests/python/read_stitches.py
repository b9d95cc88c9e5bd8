"""Reads a DST or EXP file with pyembroidery 1.5.1 and prints its counts and bounds as JSON
(the reference for `fspa inspect`)."""
import json
import sys

import pyembroidery as pe

p = pe.read(sys.argv[1], {"trim_at": None, "clipping": False})
c = [s[2] & pe.COMMAND_MASK for s in p.stitches]
b = p.bounds()
print(json.dumps({"stitches": c.count(pe.STITCH), "jumps": c.count(pe.JUMP), "trims": c.count(pe.TRIM),
                  "colour_changes": c.count(pe.COLOR_CHANGE) + c.count(pe.STOP),
                  "bounds": [b[0], b[2], -b[3], -b[1]]}))

#!/usr/bin/env python
"""Start the sit-to-stand posture explorer in the browser: the same as `explorer serve` (see
explorer/cli/serve.py for the options), from a checkout.

    python launch.py [--host 127.0.0.1] [--port 8080] [--model PATH|NAME] [--exports DIR] [--trial PATH [--grf PATH]]
                     [--session DIR|ZIP] [--lesson FILE] [--presenter] [--presenter-code CODE]
"""

import sys

from explorer.cli.serve import main

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:], prog="python launch.py"))

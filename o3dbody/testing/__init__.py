"""Tools for checking o3dbody (and your own scanner) against truth: a raw
booth-scan simulator (:mod:`.simulate`) and the evaluation of a body.json
against a truth file (:mod:`.evaluate`). The library itself never imports
this package."""

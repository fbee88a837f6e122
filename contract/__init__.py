"""The contract between pantomime's processes: what crosses a wire or lands on disk.

Trackers, the simulator, the service and the tests all import it; it imports only the
numeric core's data model (:mod:`recogniser`). It is its own package, beside the four
user-facing ones, because both trackers and the service speak it and neither may import the
other's internals: key expressions (:mod:`contract.keys`), the joint-frame and behaviour
payloads (:mod:`contract.payload`) and the recording format (:mod:`contract.recording`).
"""

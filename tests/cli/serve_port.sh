# SPDX-License-Identifier: Apache-2.0
# Shared by the tests and the benchmark that start `apprentice serve --port 0`.
# serve_port FILE...: waits up to 10 s for the server's start line
# ("listening http=ADDR:PORT tcp=...") in FILEs and prints PORT; prints
# nothing when it did not come.
serve_port() {
  local port="" _
  for _ in $(seq 100); do
    port=$(grep -ho 'listening http=[0-9.]*:[0-9]*' "$@" 2>/dev/null | sed 's/.*://' | head -1 || true)
    [[ -n $port ]] && break
    sleep 0.1
  done
  echo "$port"
}

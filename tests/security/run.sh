#!/usr/bin/env bash
# DDS Security with ros2-client's `security` feature on the vendored RustDDS (issue 6, item 7):
#
#   bash tests/security/run.sh [TARGET_DIR]     (default /tmp/wagon-security-target; removed after)
#
# Builds tests/security/sectry (its own Cargo project, outside the workspace, so that the project's
# build and Cargo.lock keep no security dependency) with ros2-client 0.12.1 `security` and the
# workspace's patched RustDDS, makes keystores with tests/security/make_keystore.sh (openssl only),
# and runs, inside a private network namespace, a publisher and a subscriber of /sec_test:
#   1. both secured, enclaves of one keystore             -> the subscriber receives the messages
#   2. secured subscriber, unsecured publisher            -> nothing
#   3. unsecured subscriber, secured publisher            -> nothing
#   4. secured subscriber, publisher with an identity of another keystore's CA -> nothing
#   5. both unsecured (the control: the program does talk without security)    -> messages
# and checks that no plaintext of the secured messages is on the wire in case 1 (a packet socket).
# Not part of tests/run.sh: the first build compiles OpenSSL bindings, ring and the X.509 crates
# (several minutes on 2 cores) and fetches them from crates.io.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
target=${1:-/tmp/wagon-security-target}
keep_target=${1:+1}
work=$(mktemp -d)
cleanup() { rm -rf "$work"; [ -n "$keep_target" ] || rm -rf "$target"; }
trap cleanup EXIT

cp -r "$root/tests/security/sectry" "$work/sectry"
# The patch path to the workspace's vendored RustDDS.
sed -i "s|^rustdds = { path = .*|rustdds = { path = \"$root/vendor/rustdds\" }|" "$work/sectry/Cargo.toml"
# Start from the workspace's lock, so the shared crates keep the versions the project uses.
cp "$root/Cargo.lock" "$work/sectry/Cargo.lock"
(cd "$work/sectry" && CARGO_TARGET_DIR=$target cargo build --release -q)
bin=$target/release/sectry

bash "$root/tests/security/make_keystore.sh" "$work/ks" /sec_pub /sec_sub > /dev/null
bash "$root/tests/security/make_keystore.sh" "$work/rogue" /sec_pub > /dev/null

unshare --map-root-user --net sh -c '
    ip link set lo up && ip link set lo multicast on || exit 1
    bin=$1 work=$2
    export WAGON_NETNS=1 RUST_LOG=${RUST_LOG:-warn}
    case_() { # name domain expect(yes|no) pub_enclave sub_enclave
        name=$1 domain=$2 expect=$3 pubdir=$4 subdir=$5
        "$bin" sub $domain $subdir > "$work/$name.sub" 2> "$work/$name.sub.log" &
        s=$!
        "$bin" pub $domain $pubdir > "$work/$name.pub" 2> "$work/$name.pub.log" &
        p=$!
        wait $s $p
        got=$(sed -n "s/^received \([0-9]*\).*/\1/p" "$work/$name.sub")
        printf "  %-52s %s\n" "$name" "$(cat "$work/$name.sub")"
        if [ "$expect" = yes ] && [ "${got:-0}" -gt 0 ]; then return 0; fi
        if [ "$expect" = no ] && [ "${got:-x}" = 0 ]; then return 0; fi
        echo "    FAILED (expected $expect); subscriber log:"; tail -n 5 "$work/$name.sub.log"; return 1
    }
    ok=0
    # Every packet on loopback during case 1 (an AF_PACKET socket; tcpdump cannot drop privileges
    # in a user namespace): counts the UDP packets and those with the plaintext "hello N".
    sniff() { # seconds file
        python3 -c "
import socket, sys, time
s = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(3))
s.bind((\"lo\", 0)); s.settimeout(0.5)
end = time.time() + float(sys.argv[1]); udp = plain = 0
while time.time() < end:
    try: p = s.recv(65535)
    except socket.timeout: continue
    if len(p) > 23 and p[12:14] == bytes([8, 0]) and p[23] == 17:
        udp += 1; plain += b\"hello \" in p
print(udp, plain)
" $1 > "$2" &
        capture=$!
        sleep 0.5
    }
    sniff 17 "$work/capture1"
    case_ "1 both secured (one keystore)" 71 yes "$work/ks/enclaves/sec_pub" "$work/ks/enclaves/sec_sub" || ok=1
    wait $capture
    case_ "2 secured subscriber, unsecured publisher" 72 no "" "$work/ks/enclaves/sec_sub" || ok=1
    case_ "3 unsecured subscriber, secured publisher" 73 no "$work/ks/enclaves/sec_pub" "" || ok=1
    case_ "4 secured subscriber, publisher of another CA" 74 no "$work/rogue/enclaves/sec_pub" "$work/ks/enclaves/sec_sub" || ok=1
    sniff 17 "$work/capture5"
    case_ "5 both unsecured (control)" 75 yes "" "" || ok=1
    wait $capture
    read udp plain < "$work/capture1"
    read udp5 plain5 < "$work/capture5"
    # The control: the same sniffer does see the plaintext of the unsecured case.
    echo "  case 5 on the wire: $udp5 UDP packets, $plain5 with the plaintext \"hello N\""
    [ "${plain5:-0}" -gt 0 ] || { echo "  the sniffer saw no plaintext in case 5: FAILED"; ok=1; }
    if [ "${udp:-0}" -gt 0 ] && [ "$plain" = 0 ]; then
        echo "  case 1 on the wire: $udp UDP packets, none with the plaintext \"hello N\""
    else
        echo "  case 1 on the wire: $udp UDP packets, $plain with the plaintext \"hello N\": FAILED"; ok=1
    fi
    exit $ok
' sh "$bin" "$work"

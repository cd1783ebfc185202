#!/usr/bin/env bash
# An SROS2-style DDS Security keystore made with the openssl command line only (no sros2 tool):
#
#   bash tests/security/make_keystore.sh KEYSTORE ENCLAVE [ENCLAVE ...]     e.g.  ks /wagon_plant /pid_controller
#
# Layout as `ros2 security create_keystore` / `create_enclave` make it: one CA (prime256v1) that is
# both the identity CA and the permissions CA,
#   KEYSTORE/public/ca.cert.pem (identity_ca.cert.pem, permissions_ca.cert.pem: links to it)
#   KEYSTORE/private/ca.key.pem (identity_ca.key.pem, permissions_ca.key.pem: links)
#   KEYSTORE/enclaves/governance.xml, governance.p7s   (signed with `openssl smime -sign`)
#   KEYSTORE/enclaves/<enclave>/{identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s,
#                                cert.pem, key.pem, permissions.xml, permissions.p7s}
# The enclave directory holds the files under the names ros2-client passes to RustDDS
# (`ContextOptions::enable_security(dir, password)` -> `with_ros_default_names`). Each enclave's
# identity certificate has subject CN=<enclave>; its permissions grant that subject publish and
# subscribe on every topic of domains 0-232, default DENY. The governance refuses unauthenticated
# participants and encrypts discovery, liveliness, submessage metadata and whole RTPS messages (so
# the payloads too). data_protection_kind (payload-level crypto) is NONE by default: between two
# RustDDS 0.15.1 participants SIGN or ENCRYPT there fails to decode almost every sample (ring
# "Unspecified" errors; SROS2's default governance has ENCRYPT there). KEYSTORE_DATA_PROTECTION=
# ENCRYPT makes that governance, to see it.
# The private keys are written unencrypted (RustDDS 0.15 does not read encrypted identity keys);
# keep the keystore's private/ and the key.pem files private.
set -euo pipefail
[ $# -ge 2 ] || { sed -n '2,4p' "$0"; exit 2; }
ks=$1; shift
mkdir -p "$ks/public" "$ks/private" "$ks/enclaves"
cd "$ks"
days=3650
data_protection=${KEYSTORE_DATA_PROTECTION:-NONE}
if [ ! -f private/ca.key.pem ]; then
    openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out private/ca.key.pem
    openssl req -x509 -new -key private/ca.key.pem -out public/ca.cert.pem -days $days \
        -subj "/CN=wagon_keystore_ca" -sha256
    for role in identity permissions; do
        ln -sf ca.cert.pem public/${role}_ca.cert.pem
        ln -sf ca.key.pem private/${role}_ca.key.pem
    done
fi
not_before=$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)

cat > enclaves/governance.xml <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
    <domain_access_rules>
        <domain_rule>
            <domains>
                <id_range>
                    <min>0</min>
                    <max>232</max>
                </id_range>
            </domains>
            <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
            <enable_join_access_control>true</enable_join_access_control>
            <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
            <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
            <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
            <topic_access_rules>
                <topic_rule>
                    <topic_expression>*</topic_expression>
                    <enable_discovery_protection>true</enable_discovery_protection>
                    <enable_liveliness_protection>true</enable_liveliness_protection>
                    <enable_read_access_control>true</enable_read_access_control>
                    <enable_write_access_control>true</enable_write_access_control>
                    <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
                    <data_protection_kind>${data_protection}</data_protection_kind>
                </topic_rule>
            </topic_access_rules>
        </domain_rule>
    </domain_access_rules>
</dds>
EOF
openssl smime -sign -text -in enclaves/governance.xml -out enclaves/governance.p7s \
    -signer public/permissions_ca.cert.pem -inkey private/permissions_ca.key.pem

for enclave in "$@"; do
    case "$enclave" in /*) ;; *) echo "an enclave is an absolute name, e.g. /wagon_plant: $enclave" >&2; exit 2 ;; esac
    dir=enclaves${enclave}
    mkdir -p "$dir"
    ln -sf "$(realpath --relative-to="$dir" public/identity_ca.cert.pem)" "$dir/identity_ca.cert.pem"
    ln -sf "$(realpath --relative-to="$dir" public/permissions_ca.cert.pem)" "$dir/permissions_ca.cert.pem"
    ln -sf "$(realpath --relative-to="$dir" enclaves/governance.p7s)" "$dir/governance.p7s"
    openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$dir/key.pem"  # PKCS#8: what RustDDS reads
    chmod 600 "$dir/key.pem"
    openssl req -new -key "$dir/key.pem" -out "$dir/req.pem" -subj "/CN=${enclave//\//\\/}" -sha256
    openssl x509 -req -in "$dir/req.pem" -CA public/identity_ca.cert.pem -CAkey private/identity_ca.key.pem \
        -out "$dir/cert.pem" -days $days -sha256 -set_serial "0x$(openssl rand -hex 8)" 2>/dev/null
    rm "$dir/req.pem"
    cat > "$dir/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
    <permissions>
        <grant name="${enclave}">
            <subject_name>CN=${enclave}</subject_name>
            <validity>
                <not_before>${not_before}</not_before>
                <not_after>${not_after}</not_after>
            </validity>
            <allow_rule>
                <domains>
                    <id_range>
                        <min>0</min>
                        <max>232</max>
                    </id_range>
                </domains>
                <publish>
                    <topics>
                        <topic>*</topic>
                    </topics>
                </publish>
                <subscribe>
                    <topics>
                        <topic>*</topic>
                    </topics>
                </subscribe>
            </allow_rule>
            <default>DENY</default>
        </grant>
    </permissions>
</dds>
EOF
    openssl smime -sign -text -in "$dir/permissions.xml" -out "$dir/permissions.p7s" \
        -signer public/permissions_ca.cert.pem -inkey private/permissions_ca.key.pem
    openssl verify -CAfile public/identity_ca.cert.pem "$dir/cert.pem" > /dev/null
    openssl smime -verify -in "$dir/permissions.p7s" -CAfile public/permissions_ca.cert.pem -out /dev/null 2>/dev/null
done
echo "keystore $(pwd): enclaves $*"

"""EBTS_DDS_PEERS / EBTS_DDS_INTERFACES: the generated Fast DDS profile, and one-line errors."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from conftest import run_cmd
from ebts_ga.ros.dds_profile import DdsSettingsError, apply, local_ipv4_addresses, profile_for
from support.errors import one_error_line

NS = {'f': 'http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles'}
LOCAL = ['127.0.0.1', '10.0.0.2', '192.168.7.9']


def parsed(text: str):
    root = ET.fromstring(text)
    whitelist = [a.text for a in root.findall('.//f:interfaceWhiteList/f:address', NS)]
    peers = [a.text for a in root.findall('.//f:initialPeersList//f:address', NS)]
    multicast = root.findall('.//f:metatrafficMulticastLocatorList', NS) + root.findall(
        './/f:defaultMulticastLocatorList', NS
    )
    builtin = root.find('.//f:useBuiltinTransports', NS).text
    span = int(root.find('.//f:maxInitialPeersRange', NS).text)
    return whitelist, peers, multicast, builtin, span


def test_peers_give_unicast_discovery_on_this_hosts_address_in_their_network():
    whitelist, peers, multicast, builtin, span = parsed(
        profile_for({'EBTS_DDS_PEERS': '10.0.0.1, 10.0.0.2,10.0.0.3'}, LOCAL)
    )
    assert whitelist == ['10.0.0.2'] and peers == ['10.0.0.1', '10.0.0.2', '10.0.0.3']
    assert multicast == [] and builtin == 'false' and span == 32


def test_interfaces_choose_the_local_addresses_and_the_participant_span_is_settable():
    env = {'EBTS_DDS_PEERS': '10.0.0.1', 'EBTS_DDS_INTERFACES': '192.168.0.0/16', 'EBTS_DDS_MAX_PARTICIPANTS': '80'}
    whitelist, peers, _, _, span = parsed(profile_for(env, LOCAL))
    assert whitelist == ['192.168.7.9'] and peers == ['10.0.0.1'] and span == 80


def test_nothing_is_generated_without_the_variables():
    env = {'FASTRTPS_DEFAULT_PROFILES_FILE': '/x/fastdds_loopback.xml'}
    assert profile_for(env, LOCAL) is None and apply(env) is None
    assert env == {'FASTRTPS_DEFAULT_PROFILES_FILE': '/x/fastdds_loopback.xml'}


def test_apply_writes_the_profile_once_and_points_fast_dds_at_it(tmp_path):
    env = {'EBTS_DDS_PEERS': '127.0.0.1', 'EBTS_DDS_INTERFACES': '127.0.0.0/8', 'XDG_RUNTIME_DIR': str(tmp_path)}
    path = apply(env)
    assert env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(path) and path.parent == tmp_path
    assert parsed(path.read_text())[0] == ['127.0.0.1'] and '127.0.0.1' in local_ipv4_addresses()
    assert apply(dict(env)) == path  # the same settings, the same file


@pytest.mark.parametrize(
    'env,message',
    [
        ({'EBTS_DDS_PEERS': '10.0.0.300'}, 'is not an IPv4 address'),
        ({'EBTS_DDS_PEERS': ' , '}, 'names no address'),
        ({'EBTS_DDS_INTERFACES': '10.0.0.0/24'}, 'needs EBTS_DDS_PEERS'),
        ({'EBTS_DDS_PEERS': '10.0.0.1', 'EBTS_DDS_INTERFACES': '10.0.0/x'}, 'is not an IPv4 network'),
        ({'EBTS_DDS_PEERS': '172.16.0.1'}, 'no address of this host is in the /24 of any peer'),
        ({'EBTS_DDS_PEERS': '10.0.0.1', 'EBTS_DDS_MAX_PARTICIPANTS': '0'}, 'must be 1..120'),
    ],
)
def test_bad_values_are_one_line(env, message):
    with pytest.raises(DdsSettingsError, match=message) as caught:
        profile_for(env, LOCAL)
    assert '\n' not in str(caught.value)


def test_a_node_with_a_bad_peer_list_exits_2_with_one_line(ros_env):
    env = {**ros_env, 'EBTS_DDS_PEERS': 'banana'}
    result = run_cmd(['ros2', 'run', 'ebts_sim', 'worker'], env=env, timeout=60)
    assert result.returncode == 2
    assert "EBTS_DDS_PEERS: 'banana' is not an IPv4 address" in one_error_line('worker', result)

/*
 * shim.c -- run the portable C device on this machine behind a loopback TCP port.
 *
 *   pendcon_shim [--port N]     (N = 0 or absent: a free port; the line "listening on PORT" says it)
 *
 * The device is powered for the shim's whole life: it ticks in real time (one pc_device_tick() per
 * sample period on CLOCK_MONOTONIC) whether or not a host is connected, keeps its state across
 * connections, and learns of a closed connection through pc_device_disconnect(). One host at a
 * time (protocol section 1.2): a second connection gets NAK 12 to its first frame and is closed.
 * The plant is the simulated pendulum of plant_sim.c. Stop it with SIGINT or SIGTERM.
 */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "../pendcon_device.h"
#include "plant_sim.h"

#define MAX_INTRUDERS 4

static volatile sig_atomic_t stop_flag = 0;
static void on_signal(int sig) { (void)sig; stop_flag = 1; }

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void nonblocking(int fd) { fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK); }

static pc_device dev;                 /* static: about 100 kB */
static plant_sim plant;

typedef struct { int fd; double since; pc_reader rd; } intruder;
static intruder intruders[MAX_INTRUDERS];

int main(int argc, char **argv)
{
    int port = 0, lfd, cfd = -1, i, one = 1;
    struct sockaddr_in a;
    socklen_t alen = sizeof a;
    pc_config cfg;
    pc_plant pl;
    static uint8_t out[65536];
    size_t out_n = 0, out_off = 0;
    double next, accept_wait = -1.0;
    int client_read;
    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--port") && i + 1 < argc) {
            char *end;
            long v = strtol(argv[++i], &end, 10);
            if (*end || v < 0 || v > 65535) {
                fprintf(stderr, "error: --port wants 0-65535, got %s\n", argv[i]);
                return 2;
            }
            port = (int)v;
        } else {
            fprintf(stderr, "usage: %s [--port N]\n", argv[0]);
            return 2;
        }
    }
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGPIPE, SIG_IGN);
    memset(&cfg, 0, sizeof cfg);
    cfg.counts_per_rev = 8192;
    cfg.u_max = 10.0;
    cfg.idle_sample_time = 1e-3;
    cfg.min_sample_time = 1e-4;
    memcpy(cfg.name, "pendcon-c-shim", 14);
    plant_sim_init(&plant, cfg.counts_per_rev);
    pl = plant_sim_interface(&plant);
    pc_device_init(&dev, &cfg, &pl);

    lfd = socket(AF_INET, SOCK_STREAM, 0);
    setsockopt(lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons((uint16_t)port);
    if (bind(lfd, (struct sockaddr *)&a, sizeof a) || listen(lfd, 4)) {
        fprintf(stderr, "error: cannot listen on 127.0.0.1:%d (%s)\n", port, strerror(errno));
        return 2;
    }
    getsockname(lfd, (struct sockaddr *)&a, &alen);
    nonblocking(lfd);
    printf("pendcon-shim: listening on %d\n", ntohs(a.sin_port));
    fflush(stdout);
    for (i = 0; i < MAX_INTRUDERS; i++)
        intruders[i].fd = -1;

    next = now_s();
    while (!stop_flag) {
        fd_set rs, ws;
        struct timeval tv;
        double wait = next - now_s();
        int maxfd = lfd;
        uint8_t buf[8192];
        if (wait < 0)
            wait = 0;
        FD_ZERO(&rs);
        FD_ZERO(&ws);
        FD_SET(lfd, &rs);
        if (cfd >= 0) {
            FD_SET(cfd, &rs);
            if (out_n > out_off)
                FD_SET(cfd, &ws);
            if (cfd > maxfd) maxfd = cfd;
        }
        for (i = 0; i < MAX_INTRUDERS; i++)
            if (intruders[i].fd >= 0) {
                FD_SET(intruders[i].fd, &rs);
                if (intruders[i].fd > maxfd) maxfd = intruders[i].fd;
            }
        tv.tv_sec = 0;
        tv.tv_usec = (long)(wait * 1e6);
        if (select(maxfd + 1, &rs, &ws, 0, &tv) < 0 && errno != EINTR)
            break;
        client_read = cfd >= 0 && FD_ISSET(cfd, &rs);
        if (client_read) {
            ssize_t n = recv(cfd, buf, sizeof buf, 0);
            if (n > 0) {
                pc_device_rx(&dev, buf, (size_t)n);
            } else if (n == 0 || (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)) {
                close(cfd);
                cfd = -1;
                pc_device_disconnect(&dev);
            }
        }
        /* a connection right after the served host's last bytes is usually that host coming
           back: accept only once its EOF had a chance to arrive (50 ms at most) */
        if (FD_ISSET(lfd, &rs) && client_read && accept_wait < 0)
            accept_wait = now_s();
        if (FD_ISSET(lfd, &rs) && (!client_read || cfd < 0 || now_s() - accept_wait > 0.05)) {
            accept_wait = -1.0;
            int nfd = accept(lfd, 0, 0);
            if (nfd >= 0) {
                nonblocking(nfd);
                setsockopt(nfd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
                if (cfd < 0) {
                    cfd = nfd;
                    out_n = out_off = 0;
                    pc_reader_init(&dev.rx);       /* a new byte stream */
                } else {
                    for (i = 0; i < MAX_INTRUDERS && intruders[i].fd >= 0; i++) {}
                    if (i == MAX_INTRUDERS) {
                        close(nfd);
                    } else {
                        intruders[i].fd = nfd;
                        intruders[i].since = now_s();
                        pc_reader_init(&intruders[i].rd);
                    }
                }
            }
        }
        for (i = 0; i < MAX_INTRUDERS; i++) {     /* a second host: NAK 12, then closed */
            intruder *x = &intruders[i];
            int done = 0;
            if (x->fd < 0)
                continue;
            if (FD_ISSET(x->fd, &rs)) {
                ssize_t n = recv(x->fd, buf, sizeof buf, 0);
                pc_frame f;
                if (n <= 0) {
                    done = 1;
                } else {
                    pc_reader_feed(&x->rd, buf, (size_t)n);
                    if (pc_reader_next(&x->rd, &f)) {
                        uint8_t frame[200];
                        size_t m = pc_encode_nak(frame, 1, f.seq, PC_E_OTHER_HOST,
                                                 "another host is connected; one host at a time");
                        if (send(x->fd, frame, m, 0) < 0) { /* closing anyway */ }
                        done = 1;
                    }
                }
            }
            if (done || now_s() - x->since > 2.0) {
                close(x->fd);
                x->fd = -1;
            }
        }
        if (now_s() >= next) {
            pc_device_tick(&dev);
            next += pc_device_period(&dev);
            if (now_s() - next > 0.2)              /* far behind (machine busy): skip ahead */
                next = now_s();
        }
        /* drain the device's output into the socket (or nowhere without a host) */
        if (out_off == out_n) {
            out_n = pc_device_tx(&dev, out, sizeof out);
            out_off = 0;
            if (cfd < 0)
                out_n = 0;
        }
        if (cfd >= 0 && out_n > out_off) {
            ssize_t n = send(cfd, out + out_off, out_n - out_off, 0);
            if (n > 0)
                out_off += (size_t)n;
            else if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
                close(cfd);
                cfd = -1;
                pc_device_disconnect(&dev);
                out_n = out_off = 0;
            }
        }
    }
    if (cfd >= 0)
        close(cfd);
    close(lfd);
    printf("pendcon-shim: stopped\n");
    return 0;
}

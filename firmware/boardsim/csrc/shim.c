/*
 * The C side of pacflyer-boardsim: everything that needs simavr's struct fields or macros.
 *
 * It loads the ELF into an ATmega2560, replaces what of simavr 1.6's peripherals is not the
 * chip's (the SPI master takes 100 us per byte whatever the clock; the TWI master reports
 * wrong status codes and ignores the bit rate; the idle CPU sleeps in wall-clock time),
 * forwards the bus and pin events to the Rust models through
 * `bs_hooks`, and counts the cycles the CPU is awake (the load the firmware's own loop
 * causes, interrupts included).
 *
 * No simulator state is ever written into the firmware's memory: the hooks act on the
 * peripheral registers and pins only, as the board's chips would.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_avr.h"
#include "sim_core.h"
#include "sim_cycle_timers.h"
#include "sim_elf.h" /* elf_firmware_t: what avr_load_firmware takes */
#include "sim_io.h"
#include "sim_irq.h"
#include "avr_adc.h"
#include "avr_eeprom.h"
#include "avr_ioport.h"
#include "avr_spi.h"
#include "avr_timer.h"
#include "avr_twi.h"
#include "avr_uart.h"

typedef struct bs_hooks {
	void *ctx;
	/* One SPI byte exchanged at the end of its transfer: MOSI in, MISO returned. */
	uint8_t (*spi_exchange)(void *ctx, uint8_t mosi);
	/* One TWI bus event (simavr's message: START/STOP/WRITE/READ with address and data).
	 * Returns 0 (no answer), 0x100 | 1 (ACK), or 0x200 | data (a byte read). */
	uint32_t (*twi_event)(void *ctx, uint8_t msg, uint8_t addr, uint8_t data);
	/* A byte the firmware sent on USART `uart`. */
	void (*uart_out)(void *ctx, uint8_t uart, uint8_t byte);
	/* A watched pin changed level; `id` is what `bs_watch_pin` was given. */
	void (*pin)(void *ctx, uint32_t id, uint32_t level);
} bs_hooks;

typedef struct bs_awake {
	uint64_t awake_cycles;   /* cycles not sleeping, since the last reset */
	uint64_t max_span;       /* longest run of awake cycles that ended since the last reset */
	uint64_t spans;          /* awake runs that ended (sleep entries) */
} bs_awake;

typedef struct bs_board {
	avr_t *avr;
	bs_hooks hooks;
	avr_spi_t *spi;
	uint8_t spi_mosi;
	avr_twi_t *twi;
	avr_adc_t *adc;
	avr_io_read_t adcl_read_simavr;
	uint16_t adc_mv[16]; /* the voltage on each ADC input, millivolts */
	uint8_t twi_op;    /* the bus step running (TWOP_*) */
	uint8_t twi_bus;   /* TWS_*: what the master holds the bus for */
	uint8_t twi_addr;  /* the last address byte sent (7-bit address << 1 | read) */
	uint8_t twi_read_ack;
	uint8_t twi_start_after_stop;
	uint8_t uart_room[4]; /* the USART's receive FIFO takes bytes (simavr's XON/XOFF) */
	bs_awake awake;
	uint64_t span_start;
	int sleeping;
	/* Awake cycles per flash word (the instruction's address), when profiling. */
	uint32_t *profile;
	uint32_t profile_words;
	/* The call graph, when profiling: a shadow of the firmware's call stack. */
	struct bs_frame *frames;
	uint32_t depth;
	uint64_t slept_cycles;
	struct bs_edge *edges;
	uint32_t edges_used;
	uint32_t edges_lost;
	/* The calls that returned in the current awake run, and those of the longest run that
	 * ended while `trace_on` was set (when profiling). */
	struct bs_trace *trace_cur;
	uint32_t trace_cur_n;
	uint32_t trace_cur_lost;
	struct bs_trace *trace_best;
	uint32_t trace_best_n;
	uint32_t trace_best_lost;
	uint64_t trace_best_span;
	uint64_t trace_best_start;
	int trace_on;
} bs_board;

/* One call on the shadow stack: the function's entry (byte address), and when it began. */
typedef struct bs_frame {
	uint32_t func;
	uint64_t start_cycle;
	uint64_t start_slept;
} bs_frame;

/* Awake cycles spent in `callee` (and what it called) when called from `caller`. */
typedef struct bs_edge {
	uint32_t caller;
	uint32_t callee;
	uint64_t cycles;
	uint64_t calls;
} bs_edge;

/* One call that returned inside an awake run: when it returned (cycles since the run began),
 * its depth on the shadow stack, the function, and its awake cycles with what it called. */
typedef struct bs_trace {
	uint32_t end_offset;
	uint32_t depth;
	uint32_t func;
	uint32_t cycles;
} bs_trace;

#define BS_TRACE_DEPTH 7   /* calls this shallow are traced */
#define BS_TRACE_CALLS 65536

#define BS_MAX_DEPTH 256
#define BS_EDGE_SLOTS 16384 /* a power of two */
/* The ATmega2560's interrupt vector table: 57 vectors of 4 bytes. */
#define BS_VECTORS_END (57 * 4)

typedef struct bs_uart_tag {
	bs_board *b;
	uint8_t uart;
} bs_uart_tag;

typedef struct bs_pin_tag {
	bs_board *b;
	uint32_t id;
} bs_pin_tag;

static void bs_nosleep(avr_t *avr, avr_cycle_count_t how_long)
{
	(void)avr;
	(void)how_long;
}

/* ---- SPI master with the chip's timing: 8 SCK periods per byte ---- */

static uint32_t spi_cycles_per_byte(bs_board *b)
{
	avr_t *avr = b->avr;
	static const uint32_t div[4] = {4, 16, 64, 128};
	uint8_t spcr = avr->data[b->spi->r_spcr];
	uint8_t spsr = avr->data[b->spi->r_spsr];
	uint32_t d = div[spcr & 3];
	if (spsr & 1) /* SPI2X */
		d /= 2;
	return 8 * d;
}

static avr_cycle_count_t spi_done(avr_t *avr, avr_cycle_count_t when, void *param)
{
	bs_board *b = param;
	(void)when;
	uint8_t miso = b->hooks.spi_exchange(b->hooks.ctx, b->spi_mosi);
	b->spi->input_data_register = miso;
	avr_raise_interrupt(avr, &b->spi->spi); /* SPIF, and the interrupt if SPIE */
	return 0;
}

static void spi_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	bs_board *b = param;
	avr_regbit_clear(avr, b->spi->spi.raised);
	avr_core_watch_write(avr, addr, v);
	if (!avr_regbit_get(avr, b->spi->spe) || !avr_regbit_get(avr, b->spi->mstr))
		return;
	b->spi_mosi = v;
	avr_cycle_timer_register(avr, spi_cycles_per_byte(b), spi_done, b);
}

static uint8_t spi_read(avr_t *avr, avr_io_addr_t addr, void *param)
{
	bs_board *b = param;
	(void)addr;
	uint8_t v = b->spi->input_data_register;
	/* Reading SPDR after SPSR clears SPIF (the datasheet's sequence; simavr's does too). */
	avr_regbit_clear(avr, b->spi->spi.raised);
	return v;
}

/* ---- TWI master with the chip's protocol and timing ---- */

/*
 * simavr 1.6's TWI master reports status 0x28 (data sent) instead of 0x18 (SLA+W acknowledged)
 * when TWDR was written before the address is sent, which every driver does (datasheet
 * ATmega2560 section 24.6), and it times the bus at 1 us per bit whatever TWBR says. So the
 * board replaces it with the datasheet's master-mode state machine: TWCR, TWDR and TWSR are
 * the chip's registers, TWINT (and the TWI interrupt) is simavr's vector, and every bus step
 * takes its SCL periods at the clock TWBR and TWPS set. The board's slaves answer through
 * `hooks.twi_event` (START with the address byte, WRITE, READ, STOP; simavr's message bits).
 */

#define TW_TWIE 0x01
#define TW_TWEN 0x04
#define TW_TWWC 0x08
#define TW_TWSTO 0x10
#define TW_TWSTA 0x20
#define TW_TWEA 0x40
#define TW_TWINT 0x80

enum { TWS_IDLE, TWS_STARTED, TWS_MT, TWS_MR }; /* bus state of the master */
enum { TWOP_NONE, TWOP_START, TWOP_SLA, TWOP_WRITE, TWOP_READ, TWOP_STOP };

static uint32_t twi_scl_cycles(bs_board *b)
{
	avr_t *avr = b->avr;
	static const uint32_t pre[4] = {1, 4, 16, 64};
	uint32_t twbr = avr->data[b->twi->r_twbr];
	return 16 + 2 * twbr * pre[avr->data[b->twi->r_twsr] & 3];
}

static void twi_status(bs_board *b, uint8_t status)
{
	avr_t *avr = b->avr;
	avr->data[b->twi->r_twsr] = (status & 0xF8) | (avr->data[b->twi->r_twsr] & 3);
}

static uint32_t twi_slave(bs_board *b, uint8_t msg, uint8_t addr, uint8_t data)
{
	return b->hooks.twi_event(b->hooks.ctx, msg, addr, data);
}

/* The bus step that was started ends: status, data, TWINT. */
static avr_cycle_count_t twi_step_done(avr_t *avr, avr_cycle_count_t when, void *param)
{
	bs_board *b = param;
	(void)when;
	uint8_t op = b->twi_op;
	b->twi_op = TWOP_NONE;
	uint8_t twdr = avr->data[b->twi->r_twdr];
	switch (op) {
	case TWOP_START:
		twi_status(b, b->twi_bus == TWS_IDLE ? 0x08 : 0x10);
		b->twi_bus = TWS_STARTED;
		break;
	case TWOP_SLA: {
		int ack = (twi_slave(b, TWI_COND_START, twdr, 0) & 0x100) != 0;
		b->twi_addr = twdr;
		if (twdr & 1) {
			b->twi_bus = TWS_MR;
			twi_status(b, ack ? 0x40 : 0x48);
		} else {
			b->twi_bus = TWS_MT;
			twi_status(b, ack ? 0x18 : 0x20);
		}
		break;
	}
	case TWOP_WRITE: {
		int ack = (twi_slave(b, TWI_COND_WRITE, b->twi_addr, twdr) & 0x100) != 0;
		twi_status(b, ack ? 0x28 : 0x30);
		break;
	}
	case TWOP_READ: {
		int master_ack = b->twi_read_ack;
		uint32_t r = twi_slave(b, TWI_COND_READ | (master_ack ? TWI_COND_ACK : 0), b->twi_addr, 0);
		/* Nobody drives SDA: the master reads the pull-ups. */
		avr->data[b->twi->r_twdr] = (r & 0x200) ? (uint8_t)r : 0xFF;
		twi_status(b, master_ack ? 0x50 : 0x58);
		break;
	}
	case TWOP_STOP:
		/* TWSTO clears when the STOP is on the bus; TWINT is not set (datasheet 24.9.2). */
		avr->data[b->twi->r_twcr] &= ~TW_TWSTO;
		twi_status(b, 0xF8);
		if (b->twi_start_after_stop) {
			b->twi_start_after_stop = 0;
			b->twi_op = TWOP_START;
			return avr->cycle + twi_scl_cycles(b);
		}
		return 0;
	default:
		return 0;
	}
	avr_raise_interrupt(avr, &b->twi->twi);
	return 0;
}

/* TWINT low, and the interrupt no longer pending (simavr's TWI vector is "sticky": serving the
 * interrupt leaves TWINT set, as on the chip, so clearing the vector leaves it too). */
static void twi_clear_twint(bs_board *b)
{
	avr_clear_interrupt(b->avr, &b->twi->twi);
	b->avr->data[b->twi->r_twcr] &= ~TW_TWINT;
}

static void twi_begin(bs_board *b, uint8_t op, uint32_t scl_periods)
{
	b->twi_op = op;
	avr_cycle_timer_register(b->avr, scl_periods * twi_scl_cycles(b), twi_step_done, b);
}

static void twcr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	bs_board *b = param;
	uint8_t old = avr->data[addr];
	/* TWINT is cleared by writing one to it; writing zero leaves it; TWWC is read-only. */
	uint8_t keep = old & (TW_TWINT | TW_TWWC);
	avr->data[addr] = (v & ~(TW_TWINT | TW_TWWC)) | keep;
	if (!(v & TW_TWEN)) {
		/* Disabling the unit ends any transfer at once. */
		avr_cycle_timer_cancel(avr, twi_step_done, b);
		b->twi_op = TWOP_NONE;
		b->twi_bus = TWS_IDLE;
		avr->data[addr] &= ~(TW_TWSTO | TW_TWSTA);
		twi_clear_twint(b);
		twi_status(b, 0xF8);
		return;
	}
	if (!(v & TW_TWINT) || b->twi_op != TWOP_NONE)
		return; /* TWINT not cleared (or the bus is busy): no new bus step */
	if (!(old & TW_TWINT) && b->twi_bus != TWS_IDLE)
		return; /* a step is only started from a TWINT-set state, or on a free bus */
	twi_clear_twint(b);
	if (v & TW_TWSTO) {
		if (b->twi_bus != TWS_IDLE)
			twi_slave(b, TWI_COND_STOP, b->twi_addr, 0);
		b->twi_bus = TWS_IDLE;
		b->twi_start_after_stop = (v & TW_TWSTA) != 0;
		twi_begin(b, TWOP_STOP, 1);
		return;
	}
	if (v & TW_TWSTA) {
		twi_begin(b, TWOP_START, 1);
		return;
	}
	switch (b->twi_bus) {
	case TWS_STARTED:
		twi_begin(b, TWOP_SLA, 9);
		break;
	case TWS_MT:
		twi_begin(b, TWOP_WRITE, 9);
		break;
	case TWS_MR:
		b->twi_read_ack = (v & TW_TWEA) != 0;
		twi_begin(b, TWOP_READ, 9);
		break;
	default:
		break;
	}
}

static void twdr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	bs_board *b = param;
	/* Written while a step runs (TWINT low during a transfer): a write collision. */
	if (b->twi_op != TWOP_NONE && !(avr->data[b->twi->r_twcr] & TW_TWINT)) {
		avr->data[b->twi->r_twcr] |= TW_TWWC;
		return;
	}
	avr->data[b->twi->r_twcr] &= ~TW_TWWC;
	avr->data[addr] = v;
}

static uint8_t twdr_read(avr_t *avr, avr_io_addr_t addr, void *param)
{
	(void)param;
	return avr->data[addr];
}

static void twsr_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	(void)param;
	/* Only the prescaler bits are writable. */
	avr->data[addr] = (avr->data[addr] & 0xF8) | (v & 3);
}

/* ---- ADC inputs 8-15 ---- */

/*
 * simavr 1.6 keeps the input voltages of ADC0..ADC7 only (`adc_values[8]`), yet its
 * ATmega2560 mux table selects ADC8..ADC15 (MUX5) and reads them past that array, so a
 * conversion of ADC12 or ADC13 (the power module) returns whatever memory follows, clipped to
 * 1023. The board therefore keeps all 16 input voltages itself and answers the data-register
 * reads of single-ended conversions of ADC8..ADC15 with simavr's own scaling of ADC0..ADC7
 * (Vin x 1023 / Vref); every other mux mode (differential, bandgap, ground) is left to
 * simavr.
 */

static uint8_t adcl_read(avr_t *avr, avr_io_addr_t addr, void *param)
{
	bs_board *b = param;
	avr_adc_t *p = b->adc;
	if (p->read_status)
		return avr->data[addr];
	uint8_t muxi = avr_regbit_get_array(avr, p->mux, ARRAY_SIZE(p->mux));
	avr_adc_mux_t mux = p->muxmode[muxi];
	if (mux.kind != ADC_MUX_SINGLE || mux.src < 8)
		return b->adcl_read_simavr(avr, addr, p);
	uint8_t refi = avr_regbit_get_array(avr, p->ref, ARRAY_SIZE(p->ref));
	uint32_t ref = p->ref_values[refi];
	uint32_t vref;
	switch (ref) {
	case ADC_VREF_VCC:
		vref = avr->vcc;
		break;
	case ADC_VREF_AREF:
		vref = avr->aref;
		break;
	case ADC_VREF_AVCC:
		vref = avr->avcc;
		break;
	default:
		vref = ref;
	}
	uint32_t reg = vref ? (uint32_t)b->adc_mv[mux.src & 15] * 0x3FF / vref : 0x3FF;
	if (reg > 0x3FF)
		reg = 0x3FF;
	if (avr_regbit_get(avr, p->adlar))
		reg <<= 6;
	avr->data[p->r_adcl] = reg;
	avr->data[p->r_adch] = reg >> 8;
	p->read_status = 1;
	return avr->data[addr];
}

static uint8_t adch_read(avr_t *avr, avr_io_addr_t addr, void *param)
{
	bs_board *b = param;
	if (b->adc->read_status == 0)
		adcl_read(avr, b->adc->r_adcl, b);
	b->adc->read_status = 2;
	return avr->data[addr];
}

/* ---- UARTs ---- */

static void uart_out_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
	bs_uart_tag *t = param;
	(void)irq;
	t->b->hooks.uart_out(t->b->hooks.ctx, t->uart, (uint8_t)value);
}

static void uart_xon_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
	bs_uart_tag *t = param;
	(void)irq;
	if (value)
		t->b->uart_room[t->uart] = 1;
}

static void uart_xoff_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
	bs_uart_tag *t = param;
	(void)irq;
	if (value)
		t->b->uart_room[t->uart] = 0;
}

static void pin_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
	bs_pin_tag *t = param;
	(void)irq;
	t->b->hooks.pin(t->b->hooks.ctx, t->id, value & 1);
}

/*
 * A timer's output pin, level as the chip drives it. With its COMnx bits set the compare
 * unit owns the pin (datasheet: "the Output Compare overrides the normal port functionality
 * of the I/O pin it is connected to"), and writes of the port register leave it alone. simavr
 * instead drives such a pin from the port register at every write of it, so a
 * read-modify-write of PORTB for the MPU-6000's chip select (PB0) cut the pulses on OC1A and
 * OC1B short: OUT1/OUT2 measured 598 us for 1500. Here the pin's edges count only while the
 * compare unit is off, and the compare unit's own waveform (its output IRQ) while it is on
 * and the pin is an output.
 */
typedef struct bs_out_tag {
	bs_board *b;
	uint32_t id;
	char port;
	uint8_t bit;
	uint16_t tccra;    /* data address of TCCRnA, whose COMnx bits connect the unit */
	uint8_t com_shift; /* COMnx1:0's position in it */
} bs_out_tag;

static int out_compare_connected(bs_out_tag *t)
{
	return (t->b->avr->data[t->tccra] >> t->com_shift) & 3;
}

static int out_pin_is_output(bs_out_tag *t)
{
	avr_ioport_state_t st;
	if (avr_ioctl(t->b->avr, AVR_IOCTL_IOPORT_GETSTATE(t->port), &st) != 0)
		return 0;
	return (st.ddr >> t->bit) & 1;
}

static void out_pin_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
	bs_out_tag *t = param;
	(void)irq;
	if (!out_compare_connected(t))
		t->b->hooks.pin(t->b->hooks.ctx, t->id, value & 1);
}

static void out_compare_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
	bs_out_tag *t = param;
	(void)irq;
	if (out_compare_connected(t) && out_pin_is_output(t))
		t->b->hooks.pin(t->b->hooks.ctx, t->id, value & 1);
}

/* ---- public ---- */

/*
 * A fresh ATmega2560 with `flash` (the image avrdude would write, from address 0) and the
 * EEPROM contents `eeprom` (may be empty).
 */
bs_board *bs_open(const uint8_t *flash, uint32_t flash_len, const uint8_t *eeprom, uint32_t ee_len,
		  uint32_t freq_hz, const bs_hooks *hooks, char *err, size_t errlen)
{
	elf_firmware_t f;
	memset(&f, 0, sizeof f);
	strcpy(f.mmcu, "atmega2560");
	f.flash = malloc(flash_len ? flash_len : 1);
	memcpy(f.flash, flash, flash_len);
	f.flashsize = flash_len;
	if (ee_len) {
		f.eeprom = malloc(ee_len);
		memcpy(f.eeprom, eeprom, ee_len);
		f.eesize = ee_len;
	}
	avr_t *avr = avr_make_mcu_by_name("atmega2560");
	if (!avr) {
		snprintf(err, errlen, "simavr has no atmega2560 core");
		return NULL;
	}
	if (avr_init(avr) != 0) {
		snprintf(err, errlen, "avr_init failed");
		return NULL;
	}
	f.frequency = freq_hz;
	avr_load_firmware(avr, &f);
	avr->frequency = freq_hz;
	/* The APM 2.5 runs the ATmega2560 and its ADC reference from 5 V. */
	avr->vcc = avr->avcc = avr->aref = 5000;
	avr->sleep = bs_nosleep;
	avr->log = LOG_ERROR;

	bs_board *b = calloc(1, sizeof *b);
	b->avr = avr;
	b->hooks = *hooks;

	/* simavr's SPI module is the handler of SPDR; keep its state, replace its timing. */
	avr_io_addr_t spdr = 0x4E; /* SPDR's data-space address on the ATmega2560 */
	avr_io_addr_t a = AVR_DATA_TO_IO(spdr);
	b->spi = (avr_spi_t *)avr->io[a].w.param;
	if (!b->spi || b->spi->r_spdr != spdr) {
		snprintf(err, errlen, "simavr's SPI module is not where expected");
		free(b);
		return NULL;
	}
	avr->io[a].w.c = spi_write;
	avr->io[a].w.param = b;
	avr->io[a].r.c = spi_read;
	avr->io[a].r.param = b;

	/* simavr's TWI module owns TWCR's handler: keep its registers and vector, replace the
	 * state machine (see "TWI master" above). */
	avr_io_addr_t twcr = 0xBC; /* TWCR's data-space address on the ATmega2560 */
	avr_io_addr_t tc = AVR_DATA_TO_IO(twcr);
	b->twi = (avr_twi_t *)avr->io[tc].w.param;
	if (!b->twi || b->twi->r_twcr != twcr) {
		snprintf(err, errlen, "simavr's TWI module is not where expected");
		free(b);
		return NULL;
	}
	avr->io[tc].w.c = twcr_write;
	avr->io[tc].w.param = b;
	avr_io_addr_t td = AVR_DATA_TO_IO(b->twi->r_twdr);
	avr->io[td].w.c = twdr_write;
	avr->io[td].w.param = b;
	avr->io[td].r.c = twdr_read;
	avr->io[td].r.param = b;
	avr_io_addr_t ts = AVR_DATA_TO_IO(b->twi->r_twsr);
	avr->io[ts].w.c = twsr_write;
	avr->io[ts].w.param = b;
	avr->data[b->twi->r_twsr] = 0xF8;
	avr->data[b->twi->r_twdr] = 0xFF;

	avr_io_addr_t adcsra = 0x7A; /* ADCSRA's data-space address on the ATmega2560 */
	b->adc = (avr_adc_t *)avr->io[AVR_DATA_TO_IO(adcsra)].w.param;
	if (!b->adc || b->adc->r_adcsra != adcsra) {
		snprintf(err, errlen, "simavr's ADC module is not where expected");
		free(b);
		return NULL;
	}
	avr_io_addr_t al = AVR_DATA_TO_IO(b->adc->r_adcl), ah = AVR_DATA_TO_IO(b->adc->r_adch);
	b->adcl_read_simavr = avr->io[al].r.c;
	avr->io[al].r.c = adcl_read;
	avr->io[al].r.param = b;
	avr->io[ah].r.c = adch_read;
	avr->io[ah].r.param = b;

	for (int u = 0; u < 4; u++) {
		char name = '0' + u;
		uint32_t flags = 0;
		avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS(name), &flags);
		/* No console echo, and no wall-clock nap when the firmware polls an empty UART. */
		flags &= ~(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
		avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS(name), &flags);
		bs_uart_tag *t = calloc(1, sizeof *t);
		t->b = b;
		t->uart = u;
		avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUTPUT),
					uart_out_hook, t);
		avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XON),
					uart_xon_hook, t);
		avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ(name), UART_IRQ_OUT_XOFF),
					uart_xoff_hook, t);
	}
	b->sleeping = avr->state == cpu_Sleeping;
	b->span_start = avr->cycle;
	return b;
}

avr_t *bs_avr(bs_board *b) { return b->avr; }
uint64_t bs_cycle(bs_board *b) { return b->avr->cycle; }
int bs_state(bs_board *b) { return b->avr->state; }

/* Watch pin `pin` of port `port` ('A'..'L'); level changes go to hooks.pin with `id`. */
int bs_watch_pin(bs_board *b, char port, uint8_t pin, uint32_t id)
{
	avr_irq_t *irq = avr_io_getirq(b->avr, AVR_IOCTL_IOPORT_GETIRQ(port), pin);
	if (!irq)
		return -1;
	bs_pin_tag *t = calloc(1, sizeof *t);
	t->b = b;
	t->id = id;
	avr_irq_register_notify(irq, pin_hook, t);
	return 0;
}

/*
 * Watch output pin `pin` of port `port`, which compare unit `comp` (0 = A, 1 = B, 2 = C) of
 * timer `timer` ('1'..'5') drives while its COMnx bits (at `com_shift` in TCCRnA, data
 * address `tccra`) are set; level changes go to hooks.pin with `id` (see `bs_out_tag`).
 */
int bs_watch_output(bs_board *b, char port, uint8_t pin, char timer, uint8_t comp,
		    uint16_t tccra, uint8_t com_shift, uint32_t id)
{
	avr_irq_t *pin_irq = avr_io_getirq(b->avr, AVR_IOCTL_IOPORT_GETIRQ(port), pin);
	avr_irq_t *oc_irq =
		avr_io_getirq(b->avr, AVR_IOCTL_TIMER_GETIRQ(timer), TIMER_IRQ_OUT_COMP + comp);
	if (!pin_irq || !oc_irq)
		return -1;
	bs_out_tag *t = calloc(1, sizeof *t);
	t->b = b;
	t->id = id;
	t->port = port;
	t->bit = pin;
	t->tccra = tccra;
	t->com_shift = com_shift;
	avr_irq_register_notify(pin_irq, out_pin_hook, t);
	avr_irq_register_notify(oc_irq, out_compare_hook, t);
	return 0;
}

/* Drive pin `pin` of port `port` from outside (an input the board's chips feed). */
int bs_drive_pin(bs_board *b, char port, uint8_t pin, uint32_t level)
{
	avr_irq_t *irq = avr_io_getirq(b->avr, AVR_IOCTL_IOPORT_GETIRQ(port), pin);
	if (!irq)
		return -1;
	avr_raise_irq(irq, level);
	return 0;
}

/* The level a pin of `port` has (PORT bit for outputs, PIN for inputs, as the chip sees it). */
int bs_pin_output(bs_board *b, char port, uint8_t pin)
{
	avr_ioport_state_t st;
	if (avr_ioctl(b->avr, AVR_IOCTL_IOPORT_GETSTATE(port), &st) < 0)
		return -1;
	return (st.port >> pin) & 1;
}

/*
 * Bytes into USART `uart`'s receiver while its FIFO has room (simavr then delivers them at
 * the configured baud); returns how many were taken. Nothing is taken before the firmware
 * enables the receiver.
 */
int bs_uart_push(bs_board *b, uint8_t uart, const uint8_t *bytes, int n)
{
	avr_irq_t *irq = avr_io_getirq(b->avr, AVR_IOCTL_UART_GETIRQ('0' + uart), UART_IRQ_INPUT);
	int i = 0;
	while (i < n && b->uart_room[uart & 3])
		avr_raise_irq(irq, bytes[i++]);
	return i;
}

/* USART `uart`'s baud divisor and double-speed bit as the firmware set them. */
uint32_t bs_uart_ubrr(bs_board *b, uint8_t uart, int *u2x)
{
	static const avr_io_addr_t ucsra[4] = {0xC0, 0xC8, 0xD0, 0x130};
	avr_t *avr = b->avr;
	avr_io_addr_t base = ucsra[uart & 3];
	*u2x = (avr->data[base] >> 1) & 1;
	return avr->data[base + 4] | ((uint32_t)(avr->data[base + 5] & 0x0F) << 8);
}

/* Millivolts on ADC input `channel` (0..15). */
void bs_adc_in(bs_board *b, uint8_t channel, uint32_t millivolts)
{
	b->adc_mv[channel & 15] = millivolts > 0xFFFF ? 0xFFFF : millivolts;
	if (channel < 8)
		avr_raise_irq(avr_io_getirq(b->avr, AVR_IOCTL_ADC_GETIRQ, channel), millivolts);
}

int bs_eeprom(bs_board *b, uint8_t *buf, uint32_t len, int write)
{
	avr_eeprom_desc_t d = {.ee = buf, .offset = 0, .size = len};
	if (write)
		return avr_ioctl(b->avr, AVR_IOCTL_EEPROM_SET, &d);
	if (avr_ioctl(b->avr, AVR_IOCTL_EEPROM_GET, &d) < 0)
		return -1;
	memcpy(buf, d.ee, len);
	return 0;
}

static avr_cycle_count_t bs_wake(avr_t *avr, avr_cycle_count_t when, void *param)
{
	(void)avr;
	(void)when;
	(void)param;
	return 0;
}

static uint16_t flash_word(avr_t *avr, uint32_t byte_addr)
{
	return avr->flash[byte_addr] | (uint16_t)avr->flash[byte_addr + 1] << 8;
}

static void edge_add(bs_board *b, uint32_t caller, uint32_t callee, uint64_t cycles)
{
	uint32_t h = (caller * 2654435761u) ^ (callee * 40503u);
	for (uint32_t i = 0; i < BS_EDGE_SLOTS; i++) {
		bs_edge *e = &b->edges[(h + i) & (BS_EDGE_SLOTS - 1)];
		if (e->calls == 0 && e->cycles == 0 && e->caller == 0 && e->callee == 0) {
			e->caller = caller;
			e->callee = callee;
			b->edges_used++;
		}
		if (e->caller == caller && e->callee == callee) {
			e->cycles += cycles;
			e->calls++;
			return;
		}
	}
	b->edges_lost++;
}

static void frame_push(bs_board *b, uint32_t func)
{
	if (b->depth >= BS_MAX_DEPTH)
		return;
	bs_frame *f = &b->frames[b->depth++];
	f->func = func;
	f->start_cycle = b->avr->cycle;
	f->start_slept = b->slept_cycles;
}

static void frame_pop(bs_board *b)
{
	if (b->depth == 0)
		return;
	bs_frame *f = &b->frames[--b->depth];
	uint32_t caller = b->depth ? b->frames[b->depth - 1].func : 0;
	uint64_t awake = (b->avr->cycle - f->start_cycle) - (b->slept_cycles - f->start_slept);
	edge_add(b, caller, f->func, awake);
	if (b->depth < BS_TRACE_DEPTH && b->trace_cur && b->trace_cur_n == BS_TRACE_CALLS)
		b->trace_cur_lost++;
	else if (b->depth < BS_TRACE_DEPTH && b->trace_cur)
		b->trace_cur[b->trace_cur_n++] = (bs_trace){
			.end_offset = (uint32_t)(b->avr->cycle - b->span_start),
			.depth = b->depth,
			.func = f->func,
			.cycles = (uint32_t)awake,
		};
}

/*
 * Follow the call stack over one avr_run: `pc0` executed, the stack pointer went from `sp0`
 * to the current one. Calls push (their target from the opcode), RET/RETI pop, and a jump
 * into the vector table with 3 bytes pushed is an interrupt (its frame named after the
 * handler it jumps to next).
 */
static void call_graph_step(bs_board *b, uint32_t pc0, uint16_t sp0)
{
	avr_t *avr = b->avr;
	uint16_t op = flash_word(avr, pc0);
	uint32_t pc1 = avr->pc;
	int pushed = (int)sp0 - (int)_avr_sp_get(avr);
	if (b->depth && b->frames[b->depth - 1].func < BS_VECTORS_END && pc1 >= BS_VECTORS_END)
		b->frames[b->depth - 1].func = pc1;
	uint32_t target = UINT32_MAX;
	if ((op & 0xFE0E) == 0x940E) {
		uint32_t k = ((uint32_t)((op & 0x01F0) >> 3 | (op & 1)) << 16) | flash_word(avr, pc0 + 2);
		target = k * 2;
	} else if ((op & 0xF000) == 0xD000) {
		int32_t k = op & 0x0FFF;
		if (k & 0x0800)
			k -= 0x1000;
		target = pc0 + 2 + 2 * k;
	} else if (op == 0x9509 || op == 0x9519) {
		uint32_t z = avr->data[30] | (uint32_t)avr->data[31] << 8;
		if (op == 0x9519)
			z |= (uint32_t)avr->data[0x5C] << 16; /* EIND */
		target = z * 2;
	} else if (op == 0x9508 || op == 0x9518) {
		frame_pop(b);
		pushed += 3;
	}
	if (target != UINT32_MAX && pushed >= 3) {
		frame_push(b, target);
		pushed -= 3;
	}
	if (pc1 < BS_VECTORS_END && pc1 != 0 && pushed >= 3)
		frame_push(b, pc1);
}

/*
 * Run until `target` cycles (or the firmware stops or crashes): returns the CPU state.
 * A timer at `target` ends a sleep exactly there, so that every step is the same number
 * of cycles whatever the firmware does.
 */
int bs_run_until(bs_board *b, uint64_t target)
{
	avr_t *avr = b->avr;
	if (avr->cycle < target)
		avr_cycle_timer_register(avr, target - avr->cycle, bs_wake, b);
	while (avr->cycle < target) {
		uint64_t before = avr->cycle;
		int was_sleeping = b->sleeping;
		avr_flashaddr_t pc = avr->pc;
		uint16_t sp = b->frames ? _avr_sp_get(avr) : 0;
		int st = avr_run(avr);
		if (b->profile && !was_sleeping && (pc >> 1) < b->profile_words)
			b->profile[pc >> 1] += (uint32_t)(avr->cycle - before);
		if (b->frames) {
			if (was_sleeping)
				b->slept_cycles += avr->cycle - before;
			else
				call_graph_step(b, pc, sp);
		}
		int now_sleeping = st == cpu_Sleeping;
		if (!was_sleeping)
			b->awake.awake_cycles += avr->cycle - before;
		if (!was_sleeping && now_sleeping) {
			uint64_t span = avr->cycle - b->span_start;
			if (span > b->awake.max_span)
				b->awake.max_span = span;
			b->awake.spans++;
			if (b->trace_cur && b->trace_on && span > b->trace_best_span) {
				bs_trace *t = b->trace_best;
				b->trace_best = b->trace_cur;
				b->trace_cur = t;
				b->trace_best_n = b->trace_cur_n;
				b->trace_best_lost = b->trace_cur_lost;
				b->trace_best_span = span;
				b->trace_best_start = b->span_start;
			}
		} else if (was_sleeping && !now_sleeping) {
			b->span_start = avr->cycle;
			b->trace_cur_n = 0;
			b->trace_cur_lost = 0;
		}
		b->sleeping = now_sleeping;
		if (st == cpu_Done || st == cpu_Crashed)
			return st;
	}
	return avr->state;
}

/*
 * Start counting the awake cycles per instruction address (a flat profile of the firmware,
 * interrupts included). Returns 0, or -1 without memory.
 */
int bs_profile_start(bs_board *b)
{
	if (b->profile)
		return 0;
	b->profile_words = (b->avr->flashend + 1) / 2;
	b->profile = calloc(b->profile_words, sizeof *b->profile);
	b->frames = calloc(BS_MAX_DEPTH, sizeof *b->frames);
	b->edges = calloc(BS_EDGE_SLOTS, sizeof *b->edges);
	b->trace_cur = calloc(BS_TRACE_CALLS, sizeof *b->trace_cur);
	b->trace_best = calloc(BS_TRACE_CALLS, sizeof *b->trace_best);
	return b->profile && b->frames && b->edges && b->trace_cur && b->trace_best ? 0 : -1;
}

/* Keep the trace of the longest awake run among those that end while `on` (when profiling). */
void bs_trace_select(bs_board *b, int on)
{
	b->trace_on = on;
}

/*
 * The longest selected awake run: its start cycle and length into `start`/`span`, its calls
 * (those BS_TRACE_DEPTH deep or less, in the order they returned) into `out`, at most `n`:
 * the number copied. `lost` gets the calls that did not fit in the trace (the last ones).
 */
uint32_t bs_trace_read(bs_board *b, bs_trace *out, uint32_t n, uint64_t *start, uint64_t *span,
		       uint32_t *lost)
{
	*start = b->trace_best_start;
	*span = b->trace_best_span;
	*lost = b->trace_best_lost;
	if (!b->trace_best)
		return 0;
	if (n > b->trace_best_n)
		n = b->trace_best_n;
	memcpy(out, b->trace_best, n * sizeof *out);
	return n;
}

/*
 * The call graph's edges into `out` (caller, callee, awake cycles, calls), at most `n`:
 * the number copied. `lost` gets the calls not counted for want of slots.
 */
uint32_t bs_profile_edges(bs_board *b, bs_edge *out, uint32_t n, uint32_t *lost)
{
	uint32_t k = 0;
	*lost = b->edges_lost;
	if (!b->edges)
		return 0;
	for (uint32_t i = 0; i < BS_EDGE_SLOTS && k < n; i++)
		if (b->edges[i].calls)
			out[k++] = b->edges[i];
	return k;
}

/* Copy up to `n` per-word counters into `out`: the number copied (0 when not profiling). */
uint32_t bs_profile_read(bs_board *b, uint32_t *out, uint32_t n)
{
	if (!b->profile)
		return 0;
	if (n > b->profile_words)
		n = b->profile_words;
	memcpy(out, b->profile, n * sizeof *out);
	return n;
}

/* The awake counters since the last call, then zeroed. */
void bs_take_awake(bs_board *b, bs_awake *out)
{
	*out = b->awake;
	memset(&b->awake, 0, sizeof b->awake);
}

/* A callback `cycles` from now; `fn` returns the absolute cycle of its next call, or 0. */
void bs_timer(bs_board *b, uint64_t cycles, avr_cycle_count_t (*fn)(avr_t *, avr_cycle_count_t, void *),
	      void *param)
{
	avr_cycle_timer_register(b->avr, cycles, fn, param);
}
